"""Shots: the frame loop of ``hairpass render``, --resume, the hair cache and the Dask farm.

``render_shot`` is the whole command as a function: plan the frames (skipping complete ones on
resume), render them in this process or on a farm, show progress, and say which failed. In this
process, frame N's EXR is written by a writer process while frame N+1 renders
(:mod:`hairpass.shots.writer`); a frame is reported done only once its file is in place.
"""

from __future__ import annotations

import logging
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path


from .. import readahead
from ..errors import HairpassError, InputError, RenderError
from ..files import frame_file, frame_path
from ..scene import load
from . import farm
from .cache import MAX_BYTES, HairCache, default_folder, key as hair_key

log = logging.getLogger("hairpass.shots")

__all__ = ["render_shot", "ShotResult", "FrameResult", "HairCache", "check_complete", "expected_channels",
           "render_task", "default_folder", "code_digest", "code_files"]

# the frame's renderer (hairpass.shots.frames: the GL stack, OpenEXR) is imported when first used, not
# with the package: `hairpass render` reads the control files ahead (read_ahead) before it loads
_FRAMES = ("FrameResult", "check_complete", "code_digest", "code_files", "expected_channels", "output_path",
           "render_task")


def __getattr__(name):
    if name in _FRAMES:
        from . import frames

        return getattr(frames, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass
class ShotResult:
    """``results``: one per frame rendered (in frame order); ``skipped``: frames --resume found complete;
    ``code``: :func:`code_digest` of this process's sources when the shot started; ``changed``: the
    source files that changed while it rendered."""

    results: list[FrameResult] = field(default_factory=list)
    skipped: list = field(default_factory=list)
    seconds: float = 0.0
    code: str = ""
    changed: list = field(default_factory=list)

    @property
    def other_code(self) -> list[FrameResult]:
        """Frames rendered by other code than the shot started with (a worker of another version, or
        sources edited during the run): they need not match the others."""
        return [r for r in self.results if r.code and self.code and r.code != self.code]

    @property
    def failed(self) -> list[FrameResult]:
        return [r for r in self.results if not r.ok]

    @property
    def ok(self) -> bool:
        return not self.failed

    def raise_for_failures(self):
        """Raise :class:`RenderError` naming the failed frames and the first reason (one line)."""
        bad = self.failed
        if not bad:
            return
        names = ", ".join("still" if r.frame is None else str(r.frame) for r in bad)
        first = bad[0]
        reason = (first.message.strip().splitlines() or ["no reason given"])[0]  # the full one was printed per frame
        raise RenderError(f"{len(bad)} of {len(self.results)} frames failed: {names} "
                          f"({_label(first.frame)}: {reason})")


def _label(frame) -> str:
    """``frame 7``, or ``still`` for a render without frames."""
    return "still" if frame is None else f"frame {frame}"


def _cache_arg(cache):
    if cache is False or cache is None:
        return None
    if cache is True:
        return str(default_folder())
    return str(cache)


def plan(scene, output, frames, resume: bool) -> tuple[list, list]:
    """(frames to render, frames skipped as complete)."""
    from .frames import check_complete, output_path

    todo, skipped = [], []
    for f in frames:
        why = check_complete(output_path(output, f), scene) if resume else "not resuming"
        (skipped if not why else todo).append(f)
        if resume and why and why != "missing":
            log.info("frame %s: %s, rendering it again", f, why)
    return todo, skipped


def render_shot(scene_path, output, frames: list[int] | None = None, *, resume: bool = False,
                workers: int = 0, scheduler: str | None = None, cache=True, progress: bool | None = None,
                dashboard: bool = False, task=None, cache_size: int | None = MAX_BYTES,
                write_behind: bool | None = None) -> ShotResult:
    """Render ``frames`` (None: one still) of the scene at ``scene_path`` to ``output`` (a #### pattern).

    resume: skip frames whose EXR is already complete (:func:`check_complete`).
    workers / scheduler: a local Dask cluster of N processes / a running scheduler's address; neither:
    this process. dashboard: serve a local farm's Dask dashboard (port 8787) and say where; for a
    scheduler, say where its dashboard is. cache: True (``$XDG_CACHE_HOME/hairpass/hairs``), a folder, ":memory:", or False;
    cache_size: the cache folder's budget in bytes, least recently used entries pruned past it (None: no limit).
    progress: a tqdm bar on stderr (None: only when stderr is a terminal).
    write_behind: write each EXR in a writer process while the next frame renders (None: when this
    process renders two frames or more with the default task; a farm's workers write their own).
    ``task``: what renders a job (default :func:`render_task`; tests give their own).
    Failed frames are in the result (``raise_for_failures`` turns them into an error); the others are written.
    """
    t0 = time.perf_counter()
    scene_path = str(Path(scene_path).resolve())
    scene = load(scene_path)  # a bad scene fails here, once, not on every frame
    if not scene.lights:
        raise InputError("the scene has no [[light]]: every lit pass (the beauty, diffuse, specular, the skin) "
                         "would be black; add a [[light]] table (type, direction, intensity)", scene_path)
    output = str(Path(output).resolve())
    frame_list = [None] if frames is None else list(frames)
    frame_path(output, frame_list[0])  # a bad pattern fails here too
    cache_folder = _cache_arg(cache)
    local = task is None and not (workers or scheduler)
    if local and not resume:
        # the first frame's control files, read by a reader process while this one loads its renderer
        read_ahead(scene, frame_list[0], cache_folder, more=len(frame_list) > 1)
    from . import frames as frames_mod   # the renderer (GL, OpenEXR)

    task = task or frames_mod.render_task
    sources = frames_mod.code_files()
    todo, skipped = plan(scene, output, frame_list, resume)
    if local and resume and todo:
        read_ahead(scene, todo[0], cache_folder, more=len(todo) > 1)
    result = ShotResult(skipped=skipped, code=frames_mod.code_digest(sources))
    if skipped:
        log.warning("resume: %d of %d frames already complete, rendering %d", len(skipped), len(frame_list),
                    len(todo))
    output_path = frames_mod.output_path
    jobs = [(scene_path, f, str(output_path(output, f)), cache_folder, cache_size) for f in todo]
    bar = progress_bar(len(jobs), progress)
    done: dict = {}

    def on_done(job, r: FrameResult):
        done[job[1]] = r
        reused = ", ".join(k for k, v in (("hair", r.cached), ("shadow maps", r.shadows_cached)) if v)
        name = _label(r.frame)
        bar.set_postfix_str(f"{name} {r.seconds:.2f}s{f' (cached {reused})' if reused else ''}", refresh=False)
        bar.update(1)
        if not r.ok:
            bar.write(f"hairpass: {name} failed: {r.message}", file=sys.stderr)
        else:
            log.info("%s: %.2fs on %s (%s)%s", name, r.seconds, r.worker, r.renderer,
                     f", cached {reused}" if reused else "")
            if r.stats:
                phases = ", ".join(f"{k[:-2]} {r.stats[k]:.2f}s" for k in r.stats if k.endswith("_s"))
                log.info("%s phases: %s, EXR write %.2fs%s", name, phases, r.write_seconds,
                         " (behind)" if r.written_behind else "")

    try:
        _dispatch(jobs, task, on_done, bar, workers, scheduler, dashboard, write_behind,
                  (lambda f: read_ahead(scene, f, cache_folder)) if local else None)
    finally:
        bar.close()
        readahead.cancel()   # what the frames did not take (one that failed before reading its hair)
    result.results = [done[f] for f in todo if f in done]
    result.seconds = time.perf_counter() - t0
    _warn_changed(result, sources)
    return result


def read_ahead(scene, frame, cache_folder=None, more: bool = False) -> bool:
    """Have ``frame``'s control-hair files read by the reader process (:mod:`hairpass.readahead`;
    forked here the first time, while this process has one thread), but for the groups whose hairs the
    cache folder already holds; ``more``: later frames will ask (a reader is started even if this one
    needs none). Whether a reader runs."""
    paths = []
    for g in scene.hair_groups:
        if not g.control:
            continue
        try:
            if cache_folder not in (None, ":memory:") and \
                    HairCache(cache_folder, None).path(hair_key(scene, frame, g)).exists():
                continue
            paths.append(frame_file(g.control, frame))
        except (OSError, HairpassError):
            continue   # a missing or unreadable input: the frame says what is wrong with it
    return readahead.start(paths) if paths or more else False


class _Quiet:
    """The bar where none is shown: its messages still go to stderr (tqdm, 60 ms to import, is not)."""

    def set_postfix_str(self, *a, **k):
        pass

    def update(self, n=1):
        pass

    def write(self, text, file=None):
        print(text, file=file or sys.stderr)

    def close(self):
        pass


def progress_bar(total: int, progress: bool | None):
    """A tqdm bar of ``total`` frames on stderr if ``progress`` (None: if stderr is a terminal), else one
    that shows nothing but the messages written through it."""
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return _Quiet()
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", desc="render", file=sys.stderr, dynamic_ncols=True)


def _dispatch(jobs, task, on_done, bar, workers, scheduler, dashboard, write_behind, ahead=None):
    """Run the jobs: on a farm (``workers`` local processes or a ``scheduler``), else in this process,
    writing behind where :func:`render_shot` says; ``on_done(job, FrameResult)`` as each finishes;
    ``ahead(frame)``, in this process, as a frame starts: the next one's inputs read ahead."""
    from . import frames

    if workers or scheduler:
        with farm.client(workers, scheduler, dashboard=dashboard) as c:
            if dashboard:
                link = farm.dashboard_link(c)
                bar.write(f"hairpass: Dask dashboard at {link}" if link else
                          "hairpass: this Dask cluster serves no dashboard", file=sys.stderr)
            farm.run(c, task, jobs, on_done,
                     lambda job, msg: frames.FrameResult(job[1], job[2], False,
                                                         message=f"no worker finished it ({msg})"))
        return
    from . import writer as writer_mod

    if write_behind is None:
        write_behind = task is frames.render_task and len(jobs) > 1
    if write_behind and not writer_mod.available():
        log.info("write-behind needs os.memfd_create (Linux): EXRs are written in this process")
        write_behind = False
    if write_behind:
        _render_writing_behind(jobs, task, on_done, writer_mod, ahead)
    else:
        for i, job in enumerate(jobs):
            _next(jobs, i, ahead)
            on_done(job, task(*job))


def _next(jobs, i: int, ahead):
    """Job ``i`` starts: the next one's inputs asked for (``ahead``), read while this one renders."""
    if ahead is not None and i + 1 < len(jobs):
        ahead(jobs[i + 1][1])


def _warn_changed(result: ShotResult, sources: dict) -> None:
    """Say so when frames were rendered by other code than the shot started with."""
    from .frames import code_files

    now = code_files()
    result.changed = sorted(k for k in sources.keys() | now.keys() if sources.get(k) != now.get(k))
    other = result.other_code
    if other or result.changed:
        names = ", ".join("still" if r.frame is None else str(r.frame) for r in other) or "none"
        files = ", ".join(result.changed[:4]) + (" ..." if len(result.changed) > 4 else "")
        log.warning("frames rendered by other hairpass code than the shot started with: %s%s; they may differ "
                    "from the others: render them again with unchanged sources", names,
                    f" (changed during the run: {files})" if result.changed else " (a worker of another version)")


def _render_writing_behind(jobs, task, on_done, writer_mod, ahead=None):
    """Render the jobs in order, each EXR handed to one writer process; ``on_done`` once it is written."""
    import dataclasses

    pending: dict = {}    # frame -> (job, the render's FrameResult), waiting for its write

    def finish(outcomes):
        for o in outcomes:
            job, r = pending.pop(o.key)
            if o.ok:
                on_done(job, dataclasses.replace(r, write_seconds=o.seconds))
            else:
                on_done(job, dataclasses.replace(r, ok=False, message=o.message, write_seconds=o.seconds))

    with writer_mod.WriteBehind() as w:
        try:
            for i, job in enumerate(jobs):
                _next(jobs, i, ahead)
                r = task(*job, writer=w)
                if r.ok:
                    pending[job[1]] = (job, r)
                finish(w.poll())
                if not r.ok:
                    on_done(job, r)
        finally:
            finish(w.drain())
            for job, r in list(pending.values()):   # not expected: every submit gets an outcome
                on_done(job, dataclasses.replace(r, ok=False, message="its EXR write never reported back"))
