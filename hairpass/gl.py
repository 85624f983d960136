"""The one OpenGL context factory: headless EGL through moderngl.

On a CPU-only Debian machine this is Mesa's llvmpipe; on an NVIDIA machine the same call gets the GPU.
We say which one we got (``GL_RENDERER``) and never pretend a software context is a GPU.
"""

from __future__ import annotations

import logging
from contextlib import contextmanager

from .errors import GLUnavailable

log = logging.getLogger("hairpass.gl")

GL_REQUIRED = 430  # SSBOs, compute shaders, image load/store
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"

_shared = None


def create_context(require: int = GL_REQUIRED):
    """A new standalone EGL context with OpenGL >= ``require``; raise :class:`GLUnavailable` with the fix."""
    try:
        import moderngl
    except ImportError as e:  # pragma: no cover - dependency missing
        raise GLUnavailable(f"moderngl is not installed ({e}); run `make test` or pip install moderngl") from e
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as e:
        raise GLUnavailable(
            f"cannot start headless OpenGL {require // 100}.{require % 100 // 10} through EGL ({e}); "
            f"on Debian/Ubuntu install: apt-get install {DEBIAN_PACKAGES}"
        ) from e
    if ctx.version_code < require:
        version = ctx.version_code
        ctx.release()
        raise GLUnavailable(f"OpenGL {version} found, {require} needed (SSBOs, compute shaders)")
    log.info("OpenGL %s: %s (%s)", ctx.version_code, renderer(ctx), ctx.info.get("GL_VENDOR", "?"))
    return ctx


def renderer(ctx) -> str:
    """``GL_RENDERER`` of a context, e.g. ``llvmpipe (LLVM 15.0.6, 256 bits)``."""
    return str(ctx.info.get("GL_RENDERER", "unknown"))


def is_software(ctx) -> bool:
    r = renderer(ctx).lower()
    return any(s in r for s in ("llvmpipe", "softpipe", "swrast", "lavapipe"))


def shared_context():
    """A process-wide context, created on first use and kept (a farm worker reuses it for every frame)."""
    global _shared
    if _shared is None:
        _shared = create_context()
    return _shared


@contextmanager
def context(ctx=None):
    """Yield ``ctx`` if given, else the shared context; releases nothing the caller did not create."""
    yield ctx if ctx is not None else shared_context()
