"""The one OpenGL context factory (headless EGL through moderngl) and the GL toolbox every stage shares.

On a CPU-only Debian machine this is Mesa's llvmpipe; on an NVIDIA machine the same call gets the GPU.
We say which one we got (``GL_RENDERER``) and never pretend a software context is a GPU.

The toolbox: uniforms (:func:`set_uniform`, :func:`set_uniform_array`), the driver's limits
(:func:`max_storage_block`), the GL objects kept per context (:func:`objects`) and the parking
framebuffer that makes releasing framebuffers safe (:func:`park`, :func:`release_framebuffer`).

Compiled shaders are kept between processes by the driver itself, and we rely on it rather than on
GL program binaries of our own (docs/render.md, "Start-up and the shader cache"): Mesa's on-disk
cache holds llvmpipe's linked programs *and* the LLVM machine code it JIT-compiles at the first draw
of each shader variant — about 3 s of CPU for a frame, paid again in every frame when the cache is
off, because each frame links its programs anew — and Mesa offers program binaries only when that
cache is on (``GL_NUM_PROGRAM_BINARY_FORMATS`` is 0 without it), so a cache of binaries would hold
nothing the driver's does not. NVIDIA's driver keeps its own (``__GL_SHADER_DISK_CACHE*``).
:func:`create_context` only makes sure Mesa's cache can be written: where its folder cannot be
(a read-only home on a farm node), it points ``MESA_SHADER_CACHE_DIR`` at a folder in the
temporary directory and says so, before the driver starts.
"""

from __future__ import annotations

import ctypes
import logging
import os
import tempfile
import weakref
from contextlib import contextmanager

import moderngl
import numpy as np

from .errors import GLUnavailable

log = logging.getLogger("hairpass.gl")

GL_REQUIRED = 430  # SSBOs, compute shaders, image load/store
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"

_shared = None


def mesa_shader_cache(env=None) -> str:
    """Where Mesa will keep compiled shaders, as a line for the log; first, where the folder Mesa
    would use cannot be written and no folder was chosen, choose one in the temporary directory
    (``MESA_SHADER_CACHE_DIR``). Call before the driver starts: Mesa reads these once."""
    env = os.environ if env is None else env
    if env.get("MESA_SHADER_CACHE_DISABLE", "").lower() in ("1", "true", "yes", "on"):
        return "off (MESA_SHADER_CACHE_DISABLE is set): llvmpipe JIT-compiles every shader again in every frame"
    chosen = env.get("MESA_SHADER_CACHE_DIR")
    base = chosen or env.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = os.path.join(base, "mesa_shader_cache")
    if _writable(folder):
        return folder
    if chosen:
        return f"off: {folder} (MESA_SHADER_CACHE_DIR) cannot be written"
    fallback = os.path.join(tempfile.gettempdir(), f"hairpass-shader-cache-{os.getuid()}")
    if not _writable(os.path.join(fallback, "mesa_shader_cache")):
        return f"off: neither {folder} nor {fallback} can be written"
    env["MESA_SHADER_CACHE_DIR"] = fallback
    return f"{fallback}/mesa_shader_cache ({folder} cannot be written)"


def _writable(folder: str) -> bool:
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def create_context(require: int = GL_REQUIRED):
    """A new standalone EGL context with OpenGL >= ``require``; raise :class:`GLUnavailable` with the fix."""
    cache = mesa_shader_cache()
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
    if "mesa" in str(ctx.info.get("GL_VERSION", "")).lower():
        log.info("Mesa shader cache: %s", cache)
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


# --- the GL toolbox every stage shares ---------------------------------------------------------------

def set_uniform(prog, name: str, value):
    """Set ``name`` if the linked program kept it (drivers drop unused uniforms). A (4, 4) array is a
    ``mat4`` (column-major, float32); another array a vector; anything else is set as it is."""
    if name not in prog:
        return
    u = prog[name]
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        u.write(np.ascontiguousarray(value.T, np.float32).tobytes())
    elif isinstance(value, np.ndarray):
        u.value = tuple(float(x) for x in value.reshape(-1))
    else:
        u.value = value


def set_uniform_array(prog, name: str, rows, dtype):
    """Fill the uniform array ``name`` with ``rows`` (each a scalar, vector or matrix), zeros past them
    up to the array's declared length; rows past that length are dropped (the caller checks counts)."""
    if name not in prog:
        return
    u = prog[name]
    n = max(u.array_length, 1)
    rows = np.asarray(rows, dtype)
    a = np.zeros((n,) + rows.shape[1:], dtype)
    k = min(n, len(rows))
    a[:k] = rows[:k]
    u.write(a.tobytes())


def run_compute(prog, n: int, local: int = 64):
    """Dispatch ``n`` invocations of a compute shader with ``local`` a group as a 2D grid of groups (one
    dimension holds at most 65535); the shader takes invocation gl_GlobalInvocationID.x +
    gl_GlobalInvocationID.y * gl_NumWorkGroups.x * local and skips those from ``n`` on."""
    groups = max((n + local - 1) // local, 1)
    gx = min(groups, 32768)
    prog.run(gx, (groups + gx - 1) // gx)


def max_storage_block(ctx) -> int:
    """The largest shader storage block the driver binds (llvmpipe: 128 MiB)."""
    return int(ctx.info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE", 1 << 27))


def max_texture_size(ctx, default: int = 16384) -> int:
    return int(ctx.info.get("GL_MAX_TEXTURE_SIZE", default))


# per context (weakly: a released context's objects go with it), then per native EGL context
_objects: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_egl = None


def _current_native() -> int:
    """The EGL context current on this thread (0 if unknown): moderngl does not make a context current
    per call, so a process holding two (a farm worker's shared one beside a caller's) may run one's
    calls in the other; objects are kept per native context so they are never used across them."""
    global _egl
    if _egl is None:
        try:
            lib = ctypes.CDLL("libEGL.so.1")
            lib.eglGetCurrentContext.restype = ctypes.c_void_p
            _egl = lib.eglGetCurrentContext
        except OSError:
            _egl = False
    return int(_egl() or 0) if _egl else 0


def objects(ctx) -> dict:
    """The GL objects kept for ``ctx`` from one use to the next (compiled programs, work buffers, the
    parking framebuffer), by name; they live as long as the context."""
    per_ctx = _objects.get(ctx)
    if per_ctx is None:
        per_ctx = _objects[ctx] = {}
    return per_ctx.setdefault(_current_native(), {})


def park(ctx):
    """Bind a 1 x 1 framebuffer kept for the context, before releasing ours: moderngl rebinds the
    current framebuffer after creating one, and a released one there is GL_INVALID_OPERATION (and a
    surfaceless EGL context has no usable framebuffer 0 to go back to)."""
    kept = objects(ctx)
    if "parking-fbo" not in kept:
        kept["parking-fbo"] = ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))])
    kept["parking-fbo"].use()


def release_framebuffer(ctx, fbo):
    """Release a framebuffer we bound, parked first (see :func:`park`)."""
    park(ctx)
    fbo.release()
