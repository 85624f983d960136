"""Issue 13's figures for the renderer as it is, measured against hairref (``bench/bench_quality.py``
prints them; ``tests/test_render_reference.py`` checks them at small sizes).

The inputs are made by hairpass' own command line in a work folder — ``hairpass groom``,
``hairpass interpolate -o hair.rib`` (exactly gerrycurl's hairs), ``hairpass render`` of a scene with
``[hair] rib`` — and the passes are read back with ``hairpass.exr``. The reference reads the same RIB
(``hairpass.rib.read_curves``: the hairs' control points, widths and opacities) and the scene's camera
numbers; nothing here reaches into the renderer's code.

Figures (all over the compared window; "footprint" = the pixels where either reference seed has any
hair, grown by one pixel — the reference's alone, so the floor does not depend on the render):

- ``mae``: mean |A − A_ref| over the footprint (the reference at ``seeds[0]``); ``mae_all``: over every
  pixel of the window.
- ``floor``: the reference's noise floor, mean |A_ref(seeds[0]) − A_ref(seeds[1])| over the same pixels
  (``floor_all`` likewise). For independent errors E|a − b| = √2 · E|a − truth| (Gaussian), so the
  reference's own error is about floor / √2 (tested).
- ``ratio``: ΣA / ΣA_ref (total coverage); ``bias_mid``: mean (A − A_ref) over the pixels with
  0.2 < A_ref < 0.8 (``n_mid`` of them).
- skin shadow: ``mae``, the means of both, and ``mae_blur`` after a Gaussian blur (σ = 1 pixel) of
  both, over the pixels the receiver covers entirely (every reference sample hits it, both seeds),
  the blurred figure over those pixels at least 3 pixels inside.
"""

from __future__ import annotations

import ast
import hashlib
import io
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np

from . import trace
from .camera import Camera

DENSE = {"density": 20000.0, "length": 0.05, "seed": 3}           # issue 13, point 1
SPARSE = {"density": 350.0, "length": 0.05, "seed": 3}            # ~2,000 hairs on Spot (5.71 area)
FUR_CAMERA = {"position": [0.0, 0.35, 3.4], "look_at": [0.0, 0.1, 0.0], "up": [0.0, 1.0, 0.0], "fov": 30.0}
FUR_LIGHT = {"name": "key", "type": "distant", "direction": [-0.4, -1.0, -0.3]}
PLANE_GROOM = {"density": 4000.0, "length": 0.12, "length_random": 0.3, "root_width": 0.003,
               "tip_width": 0.001, "seed": 1}                     # issue 13, point 2
PLANE_CAMERA = {"position": [0.0, 1.6, 1.9], "look_at": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 35.0}
PLANE_LIGHT = {"name": "key", "type": "distant", "direction": [0.3, -1.0, 0.2]}


# ------------------------------------------------------------------------------- making the inputs

def _cli(*argv):
    """Run ``hairpass`` in this process; raise with its message when it fails."""
    from hairpass.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as e:
            code = e.code
    if code:
        raise RuntimeError(f"hairpass {' '.join(map(str, argv))} failed ({code}): {err.getvalue().strip()}")
    return out.getvalue()


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def _table(name, d, array=False):
    head = f"[[{name}]]" if array else f"[{name}]"
    return "\n".join([head] + [f"{k} = {_toml_value(v)}" for k, v in d.items()]) + "\n"


def _write_if_changed(path: Path, text: str) -> bool:
    if path.is_file() and path.read_text() == text:
        return False
    path.write_text(text)
    return True


def groom(workdir, obj, params: dict, name: str = "fur") -> Path:
    """``hairpass groom`` ``obj`` with ``[groom] params``, then ``hairpass interpolate -o <name>.rib``;
    kept (not redone) while the groom file and the OBJ are unchanged. Returns the RIB's path."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    g = workdir / f"{name}.groom.toml"
    text = _table("groom", params) + f"# obj {Path(obj).resolve()} {Path(obj).stat().st_mtime_ns}\n"
    rib = workdir / f"{name}.rib"
    if _write_if_changed(g, text) or not rib.is_file():
        ch = workdir / f"{name}.xml"
        _cli("groom", obj, "-p", g, "-o", ch)
        _cli("interpolate", ch, "-o", rib)
    return rib


def write_scene(path, *, camera: dict, resolution, lights, rib, skin=None, render=None) -> Path:
    """A scene file: ``[camera]`` (with ``resolution``), ``[[light]]``s, ``[hair] rib``, optional
    ``[skin] obj`` and ``[render]`` settings."""
    path = Path(path)
    parts = [_table("camera", {**camera, "resolution": list(resolution)})]
    parts += [_table("light", l, array=True) for l in lights]
    parts.append(_table("hair", {"rib": str(Path(rib).resolve())}))
    if skin is not None:
        parts.append(_table("skin", {"obj": str(Path(skin).resolve())}))
    if render:
        parts.append(_table("render", render))
    path.write_text("\n".join(parts))
    return path


_RENDERED: dict = {}   # this process's renders: (scene text, its inputs' stats) -> (EXR path, seconds)


def render(scene_path, out=None):
    """``hairpass render SCENE -o OUT.exr``; returns (exr.Image, seconds). A scene rendered before in
    this process, with the same text and inputs (same size and time), is read back, not redone."""
    from hairpass import exr

    scene_path = Path(scene_path)
    out = Path(out) if out is not None else scene_path.with_suffix(".exr")
    text = scene_path.read_text()
    inputs = tuple((str(p), p.stat().st_size, p.stat().st_mtime_ns) for p in
                   (Path(x.split('"')[1]) for x in text.splitlines() if x.startswith(("rib =", "obj ="))))
    key = (text, inputs)
    if key in _RENDERED and Path(_RENDERED[key][0]).is_file():
        return exr.read(_RENDERED[key][0]), _RENDERED[key][1]
    t0 = time.perf_counter()
    _cli("render", scene_path, "-o", out, "--no-cache")
    seconds = time.perf_counter() - t0
    _RENDERED[key] = (out, seconds)
    return exr.read(out), seconds


def plane_obj(path, n: int = 16) -> Path:
    """A 1 × 1 plane at y = 0 centred on the origin, normal +y, n × n quads as 2n² triangles, with UVs."""
    path = Path(path)
    # Laid out from (+0.5, +0.5) toward (-0.5, -0.5): the groom's tie-break (a vertex's first edge, as
    # the comb [0, -1, 0] is along the normal here) then leans the hair toward +x +z, with the
    # light's travel (0.3, -1, 0.2), so the hairs lie across it and cast long shadows.
    g = np.linspace(0.5, -0.5, n + 1)
    lines = ["# hairref: a 1 x 1 plane, normal +y"]
    lines += [f"v {x:.6f} 0 {z:.6f}" for z in g for x in g]
    lines += [f"vt {(0.5 - x):.6f} {(z + 0.5):.6f}" for z in g for x in g]
    for j in range(n):
        for i in range(n):
            a, b = j * (n + 1) + i + 1, j * (n + 1) + i + 2
            c, d = a + n + 1, b + n + 1                  # b: the next x, c: the next z
            lines.append(f"f {a}/{a} {c}/{c} {d}/{d}")   # counter-clockwise seen from +y: normal +y
            lines.append(f"f {a}/{a} {d}/{d} {b}/{b}")
    _write_if_changed(path, "\n".join(lines) + "\n")
    return path


# ----------------------------------------------------------------------------------- the reference

_HAIRS: dict = {}      # this process's RIBs read back: (path, size, time) -> Hairs


def read_hairs(rib):
    """``hairpass.rib.read_curves(rib)`` — the hairs' control points, widths and opacities — read once
    per process while the file is unchanged (a 114,000-hair ASCII RIB takes seconds to parse)."""
    from hairpass import rib as rib_mod

    p = Path(rib)
    key = (str(p.resolve()), p.stat().st_size, p.stat().st_mtime_ns)
    if key not in _HAIRS:
        _HAIRS.clear()
        _HAIRS[key] = rib_mod.read_curves(p)
    return _HAIRS[key]


_SOURCES = sorted(Path(__file__).parent.glob("*.py"))


def _code(path: Path) -> bytes:
    """A module's code without its comments and docstrings (so editing words redoes no trace)."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(getattr(body[0], "value", None), ast.Constant) and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for p in _SOURCES:
        if p.name != "measure.py":
            h.update(_code(p))
    for x in parts:
        h.update(repr(x).encode() if not isinstance(x, (bytes, np.ndarray)) else
                 (x.tobytes() if isinstance(x, np.ndarray) else x))
    return h.hexdigest()[:20]


def _cached(workdir, key: str, fn):
    """Arrays from ``workdir/hairref_<key>.npz``, else ``fn()`` (a dict of arrays and numbers) saved
    there. The key covers the inputs and hairref's own code (not its comments or docstrings), so an
    edit to the reference's code redoes it."""
    path = Path(workdir) / f"hairref_{key}.npz"
    if path.is_file():
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in f.files} | {"cached": True}
    out = fn()
    tmp = path.with_name(path.stem + ".partial.npz")
    np.savez(tmp, **out)
    tmp.replace(path)                   # whole or not at all, if the run is stopped
    return out | {"cached": False}


def _coverage_key(rib, camera, spp, seed, window, tol_px, stratified):
    return _digest("coverage", Path(rib).read_bytes(), camera, spp, seed, window, tol_px,
                   *(() if stratified else ("plain jitter",)))


def reference_coverage(workdir, rib, camera: Camera, spp, seed, window=None, tol_px=1e-3,
                       prepared=None, stratified=True):
    """hairref's coverage of the hairs in ``rib`` (cached in ``workdir``): dict alpha, seconds."""
    key = _coverage_key(rib, camera, spp, seed, window, tol_px, stratified)

    def run():
        hairs = prepared if prepared is not None else read_hairs(rib)
        c = trace.coverage(hairs, camera, spp, seed, window=window, tol_px=tol_px, stratified=stratified)
        return {"alpha": c.alpha, "seconds": c.stats["seconds_trace"], "pairs": c.stats["pairs"],
                "segments": c.stats["segments"]}

    return _cached(workdir, key, run)


def reference_skin_shadow(workdir, rib, camera: Camera, receiver, light, spp, seed, window=None, eps=1e-4):
    """hairref's skin shadow of the hairs in ``rib`` on ``receiver`` (cached in ``workdir``)."""
    key = _digest("skin_shadow", Path(rib).read_bytes(), camera, np.asarray(receiver), light, spp, seed,
                  window, eps)

    def run():
        s = trace.skin_shadow(read_hairs(rib), camera, receiver, light, spp, seed,
                              window=window, eps=eps)
        return {"shadow": s.shadow, "hit": s.hit, "seconds": s.stats["seconds"],
                "shadow_rays": s.stats["shadow_rays"], "shadow_pairs": s.stats.get("shadow_pairs", 0)}

    return _cached(workdir, key, run)


# --------------------------------------------------------------------------------------- figures

def coverage_figures(A, ref, ref2) -> dict:
    """The figures above from the render's A and two reference seeds, all (h, w)."""
    from scipy.ndimage import binary_dilation

    A, ref, ref2 = (np.asarray(x, np.float64) for x in (A, ref, ref2))
    foot = binary_dilation((ref > 0) | (ref2 > 0), iterations=1)
    mid = (ref > 0.2) & (ref < 0.8)
    f = {
        "mae": trace.mae(A, ref, foot), "floor": trace.mae(ref, ref2, foot),
        "mae_all": trace.mae(A, ref), "floor_all": trace.mae(ref, ref2),
        "ratio": float(A.sum() / ref.sum()), "ratio_seeds": float(ref2.sum() / ref.sum()),
        "bias_mid": float((A - ref)[mid].mean()) if mid.any() else float("nan"), "n_mid": int(mid.sum()),
        "coverage_ref": float(ref.sum()), "coverage_render": float(A.sum()), "footprint": int(foot.sum()),
    }
    f["mae_over_floor"] = f["mae"] / f["floor"] if f["floor"] > 0 else float("inf")
    return f


def measure_coverage(workdir, obj, *, groom_params=DENSE, resolution=(480, 360), camera=FUR_CAMERA,
                     render_settings=None, spp: int = 256, seeds=(1, 2), window=None,
                     tol_px: float = 1e-3, stratified: bool = True, name: str | None = None) -> dict:
    """Point 1 of issue 13: the render's ``A`` against hairref's coverage.

    ``obj`` (Spot) is groomed with ``groom_params`` and rendered alone (no ``[skin]``) at ``resolution``
    from ``camera`` with one distant light and the ``[render]`` keys ``render_settings``; hairref traces
    the same hairs at ``spp`` for each of ``seeds`` over ``window`` (x0, y0, w, h) of the frame (default:
    all of it), one ray per stratum (``stratified``; False: plain uniform jitter, a noisier floor).
    Returns the figures of ``coverage_figures`` plus ``seconds_render``,
    ``seconds_reference`` (each seed's, 0 when cached), ``hairs`` and the images under ``images``."""
    workdir = Path(workdir)
    name = name or f"fur_{_digest(groom_params)[:8]}"
    rib = groom(workdir, obj, groom_params, name)
    tag = _digest(name, resolution, camera, render_settings)[:8]
    scene = write_scene(workdir / f"{name}_{tag}.toml", camera=camera, resolution=resolution,
                        lights=[FUR_LIGHT], rib=rib, render=render_settings)
    img, seconds_render = render(scene)
    cam = Camera.make(camera["position"], camera["look_at"], camera["up"], camera["fov"], resolution)
    x0, y0, w, h = trace._window(cam, window)
    A = img.layers[""][y0:y0 + h, x0:x0 + w, 3]
    hairs = None
    refs = []
    for s in seeds:
        key_args = (workdir, rib, cam, spp, s, (x0, y0, w, h), tol_px)
        if hairs is None:   # one flattening for both seeds (made only if a seed is not cached)
            probe = _coverage_key(rib, cam, spp, s, (x0, y0, w, h), tol_px, stratified)
            if not (workdir / f"hairref_{probe}.npz").is_file():
                hairs = trace.prepare(read_hairs(rib), cam, (x0, y0, w, h), tol_px)
        refs.append(reference_coverage(*key_args, prepared=hairs, stratified=stratified))
    f = coverage_figures(A, refs[0]["alpha"], refs[1]["alpha"])
    f.update(seconds_render=seconds_render,
             seconds_reference=[0.0 if r["cached"] else float(r["seconds"]) for r in refs],
             pairs=int(refs[0]["pairs"]), segments=int(refs[0]["segments"]), spp=spp,
             window=(x0, y0, w, h), hairs=int(img.meta.get("hairCount", -1)),
             images={"A": A, "ref": refs[0]["alpha"], "ref2": refs[1]["alpha"]})
    return f


def measure_skin_shadow(workdir, *, groom_params=PLANE_GROOM, resolution=(400, 300), camera=PLANE_CAMERA,
                        light=PLANE_LIGHT, render_settings=None, spp: int = 256, seeds=(1, 2),
                        window=None, eps: float = 1e-4, blur_sigma: float = 1.0, plane_quads: int = 16) -> dict:
    """Point 2 of issue 13: ``skin_shadow_<light>`` of a groomed 1 × 1 plane against hairref's
    shadow rays from the plane, per pixel. Returns mae, mean_render, mean_ref, mae_blur, floor (the
    two seeds' MAE) and floor_blur over the pixels described in the module docstring, with
    ``seconds_render``, ``seconds_reference`` and the images under ``images``."""
    from scipy.ndimage import binary_erosion, gaussian_filter

    from hairpass import obj as obj_mod

    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    plane = plane_obj(workdir / f"plane{plane_quads}.obj", plane_quads)
    name = f"plane_{_digest(groom_params, plane_quads)[:8]}"
    rib = groom(workdir, plane, groom_params, name)
    tag = _digest(name, resolution, camera, light, render_settings)[:8]
    scene = write_scene(workdir / f"{name}_{tag}.toml", camera=camera, resolution=resolution,
                        lights=[light], rib=rib, skin=plane, render=render_settings)
    img, seconds_render = render(scene)
    cam = Camera.make(camera["position"], camera["look_at"], camera["up"], camera["fov"], resolution)
    x0, y0, w, h = trace._window(cam, window)
    S = img.layers[f"skin_shadow_{light['name']}"][y0:y0 + h, x0:x0 + w, 0].astype(np.float64)
    mesh = obj_mod.read(plane)
    receiver = np.asarray(mesh.P, np.float64)[mesh.triangles]
    lt = trace.DistantLight(np.asarray(light["direction"], np.float64)) if light["type"] == "distant" \
        else trace.SpotLight(np.asarray(light["position"], np.float64))
    refs = [reference_skin_shadow(workdir, rib, cam, receiver, lt, spp, s, (x0, y0, w, h), eps)
            for s in seeds]
    full = (refs[0]["hit"] == 1.0) & (refs[1]["hit"] == 1.0)
    inner = binary_erosion(full, iterations=3)
    ref, ref2 = refs[0]["shadow"], refs[1]["shadow"]
    blur = lambda x: gaussian_filter(np.where(full, x, 0.0), blur_sigma, mode="nearest")
    f = {
        "mae": trace.mae(S, ref, full), "floor": trace.mae(ref, ref2, full),
        "mean_render": float(S[full].mean()), "mean_ref": float(ref[full].mean()),
        "mean_ref2": float(ref2[full].mean()),
        "mae_blur": trace.mae(blur(S), blur(ref), inner), "floor_blur": trace.mae(blur(ref), blur(ref2), inner),
        "pixels": int(full.sum()), "spp": spp, "window": (x0, y0, w, h), "seconds_render": seconds_render,
        "seconds_reference": [0.0 if r["cached"] else float(r["seconds"]) for r in refs],
        "hairs": int(img.meta.get("hairCount", -1)),
        "images": {"skin_shadow": S, "ref": ref, "ref2": ref2, "hit": refs[0]["hit"]},
    }
    f["mean_diff"] = f["mean_render"] - f["mean_ref"]
    return f
