"""One frame of a shot, rendered by whoever runs it (this process or a farm worker), and what --resume skips.

A frame is: the scene, the skin OBJ of that frame, the hairs of that frame (from the cache, or
interpolated from its control-hair file), the passes, one EXR written whole or not at all. A frame that
fails says why in its :class:`FrameResult`; it never raises into the loop, so the other frames go on.
"""

from __future__ import annotations

import hashlib
import logging
import os
import socket
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import OpenEXR

from .. import gl, glsl, render
from .. import scene as scene_mod
from ..errors import HairpassError
from ..files import frame_path
from .cache import HairCache

log = logging.getLogger("hairpass.shots")


@dataclass(frozen=True)
class FrameResult:
    """What became of one frame.

    frame: the frame number (None for a still); path: the EXR; ok: written and complete;
    seconds: wall time of the frame in the process that rendered it; message: why it failed;
    cached: its hairs came from the hair cache; worker: ``host:pid`` of the process; renderer: GL_RENDERER;
    context: an id of the GL context it used (one per process: the same for all of a worker's frames);
    code: :func:`code_digest` of the sources where and when it was rendered; shadows_cached: its shadow
    maps were read from the cache, not built; write_seconds: how long its EXR write took (in the
    writer process when written behind, else included in ``seconds``); written_behind: by the
    write-behind process (:mod:`hairpass.shots.writer`); stats: the renderer's timings
    (:func:`hairpass.render.render_frame`'s ``stats``: ``load_s``, ``plan_s``, ``shadow_s``, ``setup_s``,
    ``skin_s``, ``hair_s``, ...).
    """

    frame: int | None
    path: str
    ok: bool
    seconds: float = 0.0
    message: str = ""
    cached: bool = False
    worker: str = ""
    renderer: str = ""
    context: int = 0
    code: str = ""
    shadows_cached: bool = False
    write_seconds: float = 0.0
    written_behind: bool = False
    stats: dict = field(default_factory=dict, compare=False)


def code_files() -> dict[str, str]:
    """sha256 of every source that makes a frame's pixels: the ``hairpass`` package's ``.py`` files and
    the shaders in ``glsl/`` (read at compile time, on every frame), by path."""
    out = {}
    for base, pattern in ((Path(__file__).resolve().parents[1], "*.py"), (glsl.shader_dir(), "*.glsl")):
        for p in sorted(base.rglob(pattern)):
            out[f"{base.name}/{p.relative_to(base).as_posix()}"] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def code_digest(files: dict[str, str] | None = None) -> str:
    """One short digest of :func:`code_files`: two frames with the same inputs and the same digest have
    the same bytes; a farm worker with another digest runs other code (another version, or files edited
    since the shot started)."""
    files = code_files() if files is None else files
    return hashlib.sha256(repr(sorted(files.items())).encode()).hexdigest()[:16]


def output_path(output, frame) -> Path:
    return frame_path(output, frame)


def expected_channels(scene) -> list[str]:
    """The channels every frame of ``scene`` must have: the pass table of shared/DESIGN.md."""
    ch = ["R", "G", "B", "A", "colour.R", "colour.G", "colour.B", "depth.Z"]
    for light in scene.lights:
        n = light.name
        ch += [f"diffuse_{n}.{c}" for c in "RGB"] + [f"specular_{n}.{c}" for c in "RGB"] + [f"shadow_{n}.Y"]
    if scene.skin is not None:
        ch += [f"skin.{c}" for c in "RGBA"] + [f"skin_shadow_{light.name}.Y" for light in scene.lights]
    return ch


def check_complete(path, scene) -> str:
    """Why the EXR at ``path`` is not a complete frame of ``scene`` ("" if it is).

    Complete: OpenEXR reads every pixel of it, it has every channel of the pass table, its display window
    is the camera's resolution and its data window lies within it (``[render] crop`` writes the box of
    the pixels with content). (Files are written to a temporary name and renamed, so a killed run leaves
    either a whole frame or none; this also catches files damaged or left by something else.)
    """
    path = Path(path)
    if not path.is_file():
        return "missing"
    try:
        f = OpenEXR.File(str(path), separate_channels=True)
        header, channels = f.parts[0].header, f.parts[0].channels
        (x0, y0), (x1, y1) = (tuple(int(v) for v in c) for c in header["dataWindow"])
        (X0, Y0), (X1, Y1) = (tuple(int(v) for v in c) for c in header.get("displayWindow", header["dataWindow"]))
        shapes = {tuple(c.pixels.shape) for c in channels.values()}
    except Exception as e:
        return f"unreadable ({e})"
    missing = [c for c in expected_channels(scene) if c not in channels]
    if missing:
        return f"lacks {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}"
    w, h = scene.camera.resolution
    if (X0, Y0, X1 - X0 + 1, Y1 - Y0 + 1) != (0, 0, w, h):
        return f"is {X1 - X0 + 1}x{Y1 - Y0 + 1}, the scene renders {w}x{h}"
    if not (0 <= x0 <= x1 < w and 0 <= y0 <= y1 < h) or shapes - {(y1 - y0 + 1, x1 - x0 + 1)}:
        return f"has a data window ({x0}, {y0}) - ({x1}, {y1}) outside its {w}x{h} picture, or channels of another size"
    return ""


# per process: scenes by (path, mtime) and caches by folder, so a farm worker loads each once
_scenes: dict = {}
_caches: dict = {}


def _scene(scene_path):
    p = Path(scene_path)
    k = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else 0)
    if k not in _scenes:
        _scenes.clear()
        _scenes[k] = scene_mod.load(p)
    return _scenes[k]


def _cache(folder, max_bytes):
    if (folder, max_bytes) not in _caches:
        _caches[folder, max_bytes] = HairCache(None if folder == ":memory:" else folder, max_bytes)
    return _caches[folder, max_bytes]


def render_task(scene_path: str, frame: int | None, out_path: str, cache_folder: str | None,
                cache_max_bytes: int | None = None, writer=None) -> FrameResult:
    """Render one frame to ``out_path`` in this process, with its one shared EGL context.

    ``cache_folder``: the hair cache's folder, ":memory:" for this process's memory only, None for no
    cache; ``cache_max_bytes``: its size budget (None: none). A folder also keeps the frame's shadow
    maps, keyed by what they are made of (not the camera).
    ``writer``: a :class:`hairpass.shots.writer.WriteBehind` to hand the EXR to (the result's ``ok``
    then means rendered and handed over: the shot loop waits for the write's outcome); None: written here.
    Never raises for a bad frame: the result says what went wrong.
    """
    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    cached = False
    ctx = None
    code = ""
    try:
        code = code_digest()
        scene = _scene(scene_path)
        ctx = gl.shared_context()
        hairs = shadows = loader = skin = None
        if cache_folder is not None:
            cache = _cache(cache_folder, cache_max_bytes)
            # the skin first: the hair's control file may still be on its way (hairpass.readahead)
            skin = render.load_skin(scene, frame)
            hairs, cached = cache.groups(scene, frame, render.load_hair)
            loader = cache.loader(render.load_hair)   # the neighbours' hair too (motion), by group
            shadows = cache if cache.folder is not None else None   # the maps too, on disk
        hits = shadows.shadow_hits if shadows is not None else 0
        timed = {}
        stats: dict = {}
        render.write_frame(scene, frame, out_path, ctx=ctx, hairs=hairs, skin=skin, shadow_cache=shadows, stats=stats,
                           loader=loader,
                           writer=_timed_write(timed) if writer is None else
                           (lambda *a, **k: writer.submit(*a, key=frame, **k)))
        shadows_cached = shadows is not None and shadows.shadow_hits > hits
    except HairpassError as e:   # said with the scene's file when the error names none of its own
        msg = str(e) if getattr(e, "path", None) is not None else f"{scene_path}: {e}"
        return FrameResult(frame, out_path, False, time.perf_counter() - t0, msg, cached, worker,
                           gl.renderer(ctx) if ctx else "", code=code)
    except Exception as e:  # a bug, not bad input: keep the place it happened
        where = traceback.extract_tb(e.__traceback__)[-1]
        msg = f"{type(e).__name__}: {e} (at {Path(where.filename).name}:{where.lineno})"
        log.debug("frame %s", frame, exc_info=True)
        return FrameResult(frame, out_path, False, time.perf_counter() - t0, msg, cached, worker,
                           gl.renderer(ctx) if ctx else "", code=code)
    return FrameResult(frame, out_path, True, time.perf_counter() - t0, "", cached, worker, gl.renderer(ctx),
                       id(ctx), code, shadows_cached, timed.get("s", 0.0), writer is not None,
                       {k: v for k, v in stats.items() if isinstance(v, (int, float, str))})


def _timed_write(out: dict):
    """``exr.write``, its time kept in ``out["s"]``."""
    from .. import exr

    def write(*a, **k):
        t = time.perf_counter()
        try:
            return exr.write(*a, **k)
        finally:
            out["s"] = time.perf_counter() - t
    return write
