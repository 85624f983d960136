"""The interpolated-hair cache: a frame's hairs keyed by a hash of everything they are made from.

The thesis caches gerrycurl's RIB and reads it back with ReadArchive "for shots where the hair does not
move and the underlying skin does not deform" (§5.3). Here the key is the *content* of the inputs — the
control-hair file of the frame (or its pre-interpolated RIB), every ``[hair] curves`` file, the hair
options, and the source of the code that turns them into hairs — never their names or dates. A still
shot, a held frame or a re-render after a lighting change therefore reuses the hairs; any change to the
groom, the options or the interpolation code makes a new key. The camera, lights and shading are not in
the key: they do not change the hairs.

Entries are uncompressed ``.npz`` files (one per key, written atomically), and each process also keeps
the last entries in memory (a frame's groups and its neighbours'), so a farm worker on a still shot
interpolates once and reads nothing after. Each group of hair has its own key (its own files and
options), so a shot of several groups interpolates each once, and a change to one re-makes only it.
The same folder holds the frames' shadow maps (``.exr``, :mod:`hairpass.shadow`), keyed by the content
they are made of (lights, hair, skin, the shadow code; not the camera), so that a re-render that only
moves the camera or changes the shading reads its maps instead of building them.
The folder is kept under a size budget (``MAX_BYTES``, ``--cache-size``): after each new entry the
least recently used ones (by modification time, which a read refreshes) are deleted until the rest
fit; the entry just written is never one of them. Farm workers pruning at once only race to delete
the same file, which is harmless; a reader whose entry vanished has a miss.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import os
from collections import OrderedDict
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..files import atomic_path, frame_path, has_pattern
from ..model import Hairs

log = logging.getLogger("hairpass.shots")

FORMAT = 1  # bump when the entry layout changes
MAX_BYTES = 10 << 30  # a cache folder's default size budget (10 GiB: ~400 frames of 300,000 hairs)
# modules whose source changes the hairs; a missing one is simply not hashed
CODE = ("hairpass.interpolate", "hairpass.controlfile", "hairpass.model", "hairpass.curves",
        "hairpass.hairfile", "hairpass.usd", "hairpass.rib", "hairpass.render.sources")


def default_folder() -> Path:
    """``$XDG_CACHE_HOME/hairpass/hairs`` (``~/.cache/hairpass/hairs`` when unset)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "hairpass" / "hairs"


_file_digests: dict[tuple, str] = {}


def file_digest(path) -> str:
    """sha256 of a file's bytes, memoised on (path, size, mtime) so a still shot hashes its inputs once."""
    path = Path(path)
    st = path.stat()
    k = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    d = _file_digests.get(k)
    if d is None:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        d = _file_digests[k] = h.hexdigest()
    return d


_code_digest: str | None = None


def code_digest() -> str:
    """A hash of the source of the modules in ``CODE`` (packages: every .py file under them)."""
    global _code_digest
    if _code_digest is None:
        h = hashlib.sha256()
        for name in CODE:
            try:
                spec = importlib.util.find_spec(name)
            except ModuleNotFoundError:
                spec = None
            if spec is None or not spec.origin:
                h.update(f"{name}:absent".encode())
                continue
            origin = Path(spec.origin)
            files = sorted(origin.parent.rglob("*.py")) if origin.name == "__init__.py" else [origin]
            for f in files:
                h.update(f"{name}:{f.name}".encode())
                h.update(f.read_bytes())
        _code_digest = h.hexdigest()
    return _code_digest


def input_files(scene, frame, group=None) -> list[tuple[str, Path]]:
    """The files a frame's hairs (of ``group``, one of ``scene.hair_groups``; default: the ``[hair]``)
    are made from: (role, path)."""
    hair = group if group is not None else scene.hair
    out = []
    for role in ("control", "rib"):
        p = getattr(hair, role)
        if p:
            out.append((role, frame_path(p, frame) if has_pattern(p) and frame is not None else Path(p)))
    for p in hair.curves:
        out.append(("curves", frame_path(p, frame) if has_pattern(p) and frame is not None else Path(p)))
    return out


def key(scene, frame, group=None) -> str:
    """The cache key of a frame's hairs of ``group`` (one of ``scene.hair_groups``; default: the
    ``[hair]``), hex sha256: each group is interpolated once and kept under its own key. Raises
    FileNotFoundError if an input is missing."""
    hair = group if group is not None else scene.hair
    h = hashlib.sha256(f"hairpass-hairs-{FORMAT}".encode())
    h.update(code_digest().encode())
    # the [hair] options; the paths themselves are not part of the key, their contents are
    h.update(repr(sorted(hair.options().items())).encode())
    if hair.lod_hairs_per_pixel is not None:   # level of detail by the camera: the camera makes the hairs
        cam = scene.camera
        h.update(repr((cam.position.tolist(), cam.look_at.tolist(), cam.up.tolist(), cam.fov,
                       cam.resolution, cam.near)).encode())
    for role, path in input_files(scene, frame, hair):
        h.update(f"{role}:{file_digest(path)}".encode())
    return h.hexdigest()


class HairCache:
    """Hairs by key, on disk under ``folder`` (None: memory only) and the last one in memory.

    ``max_bytes``: the folder's size budget (None: none). ``hits``/``misses`` (hairs) and
    ``shadow_hits``/``shadow_misses`` (shadow maps) count what happened in this process; ``pruned`` the
    entries it deleted. The folder also serves ``hairpass.shadow.build(cache=...)``: see
    :meth:`shadow_path`.
    """

    def __init__(self, folder=None, max_bytes: int | None = MAX_BYTES):
        self.folder = Path(folder) if folder is not None else None
        self.max_bytes = max_bytes
        self.pruned = 0
        self._last: OrderedDict[str, Hairs] = OrderedDict()   # the last entries used, newest last
        self.keep = 1   # how many: a frame's groups, and its neighbours' (groups() raises it)
        self.hits = 0
        self.misses = 0
        self.shadow_hits = 0
        self.shadow_misses = 0
        self._written: set = set()   # entries this process wrote (one of them pruned: the budget is too small)
        self._warned = False

    def path(self, k: str) -> Path:
        return self.folder / k[:2] / f"{k}.npz"

    # the shadow stage's cache protocol (hairpass.shadow.build(cache=...)): maps by their key
    def shadow_path(self, k: str) -> Path:
        return self.folder / k[:2] / f"{k}.exr"

    def used(self, path: Path):
        """A shadow entry was read: the last to be pruned."""
        self.shadow_hits += 1
        try:
            os.utime(path)
        except FileNotFoundError:
            pass

    def stored(self, path: Path):
        """A shadow entry was written: keep the folder within its budget."""
        self.shadow_misses += 1
        self._written.add(Path(path))
        self.prune(keep=Path(path))

    def _remember(self, k: str, hairs: Hairs):
        self._last[k] = hairs
        self._last.move_to_end(k)
        while len(self._last) > self.keep:
            self._last.popitem(last=False)

    def get(self, k: str) -> Hairs | None:
        if k in self._last:
            self._last.move_to_end(k)
            return self._last[k]
        if self.folder is None:
            return None
        p = self.path(k)
        if not p.is_file():
            return None
        try:
            with np.load(p) as z:
                hairs = Hairs(**{f.name: z[f.name] for f in fields(Hairs)}).validate()
            os.utime(p)  # recently used: the last to be pruned
        except FileNotFoundError:  # pruned by another process just now
            return None
        except Exception as e:  # a damaged entry is a miss, and is replaced
            log.warning("hair cache: ignoring damaged entry %s (%s)", p, e)
            return None
        self._remember(k, hairs)
        return hairs

    def put(self, k: str, hairs: Hairs):
        self._remember(k, hairs)
        if self.folder is None:
            return
        with atomic_path(self.path(k), suffix=".npz") as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **{fl.name: getattr(hairs, fl.name) for fl in fields(Hairs)})
        self._written.add(self.path(k))
        self.prune(keep=self.path(k))

    def prune(self, keep: Path | None = None) -> int:
        """Delete the least recently used entries until the folder fits ``max_bytes``; the bytes freed."""
        if self.folder is None or self.max_bytes is None:
            return 0
        entries = []
        for p in (q for pattern in ("*/*.npz", "*/*.exr") for q in self.folder.glob(pattern)):
            try:
                st = p.stat()
            except FileNotFoundError:
                continue
            entries.append((st.st_mtime_ns, st.st_size, p))
        total = sum(e[1] for e in entries)
        freed = 0
        for _, size, p in sorted(entries):  # least recently used first
            if total <= self.max_bytes:
                break
            if p == keep:
                continue
            try:
                p.unlink()
                freed += size
                self.pruned += 1
            except FileNotFoundError:
                pass
            total -= size
            if p in self._written and not self._warned:   # a render wider than the budget: nothing it
                self._warned = True                       # writes lives long enough to be read again
                log.warning("cache %s: its %.1f GiB budget is smaller than what this render stores, so its own "
                            "entries are deleted before they can be reused; raise --cache-size (a 2048² deep "
                            "shadow map is about 90 MB a light a frame)", self.folder, self.max_bytes / 2**30)
        if freed:
            log.info("cache: pruned %.0f MiB to stay within %.1f GiB", freed / 2**20, self.max_bytes / 2**30)
        return freed

    def groups(self, scene, frame, load) -> tuple[list[Hairs], bool]:
        """The frame's hairs, one Hairs per group of ``scene``, each from the cache or
        ``load(group, frame, camera)`` stored under its own key; (hairs, every group a hit)."""
        out, hit_all = [], True
        self.keep = max(self.keep, 3 * len(scene.hair_groups))   # a frame and its two neighbours, in memory
        for g in scene.hair_groups:
            try:
                k = key(scene, frame, g)
            except FileNotFoundError:
                out.append(load(g, frame, scene.camera))   # let the loader say which input is missing
                hit_all = False
                continue
            got = self.get(k)
            if got is None:
                self.misses += 1
                got = load(g, frame, scene.camera)
                self.put(k, got)
                hit_all = False
            else:
                self.hits += 1
            out.append(got)
        return out, hit_all

    def loader(self, load):
        """A ``loader(scene, frame)`` for the renderer (its frame's and its neighbours' hair) reading
        through this cache; ``load(group, frame, camera)`` makes a group's hairs on a miss."""
        return lambda scene, frame: self.groups(scene, frame, load)[0]

    def hairs(self, scene, frame, load) -> tuple[Hairs, bool]:
        """The frame's hairs from the cache, or ``load(scene, frame)`` stored under its key; (hairs, hit)."""
        try:
            k = key(scene, frame)
        except FileNotFoundError:
            return load(scene, frame), False  # let the loader say which input is missing
        hit = self.get(k)
        if hit is not None:
            self.hits += 1
            return hit, True
        self.misses += 1
        hairs = load(scene, frame)
        self.put(k, hairs)
        return hairs, False
