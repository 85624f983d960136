"""groom(): one control hair per skin vertex (per distinct corner UV), in the pose of one frame.

The thesis' Houdini network (§4.3): areas and uncombed normals from the rest model, the parameters
evaluated at the points, a Bezier line bent, twisted and oriented in its own space, then copied onto the
animated model. Here each hair is built in its vertex's *local frame* — z the area-weighted surface
normal, x the vertex's first incident edge (in file order) projected on the tangent plane, y = z × x —
so the same local CVs placed in another pose's frame follow the skin: a rigid motion of the skin moves
the control hairs rigidly, and a deformation carries them with it. Only topology picks the edge, so the
frame is the same vertex-fixed frame on every pose.
"""

from __future__ import annotations

import numpy as np

from .. import limits
from ..errors import InputError
from ..model import ControlHairs, Hairs, Mesh
from ..obj import face_normals, vertex_normals
from . import maps
from .deform import grow
from .params import PARAMS, GroomParams, MapSpec, load_params
from ..random import f_r, key, uniform
from ..obj import check_pose
from ..param import COORD_MAX

SHAPE = ("length", "length_random", "bend", "bend_rolloff", "bend_random", "orientation",
         "orientation_random", "twist", "twist_rolloff", "twist_random", "comb_strength")


def rest_areas(mesh: Mesh) -> np.ndarray:
    """(T,) float32 triangle areas: |(P1 - P0) x (P2 - P0)| / 2."""
    return (0.5 * np.linalg.norm(face_normals(mesh.P, mesh.triangles), axis=1)).astype(np.float32)


def local_frames(mesh: Mesh) -> np.ndarray:
    """(V, 3, 3) float64: rows (tangent, bitangent, normal) of each vertex's frame in this pose."""
    fn = face_normals(mesh.P, mesh.triangles)
    n = np.zeros((len(mesh.P), 3))
    for k in range(3):
        np.add.at(n, mesh.triangles[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    tri = mesh.triangles.astype(np.int64)
    flat = tri.reshape(-1)
    verts, first = np.unique(flat, return_index=True)
    t_of, k_of = first // 3, first % 3
    nxt = np.zeros(len(mesh.P), np.int64)
    nxt[verts] = tri[t_of, (k_of + 1) % 3]
    P = mesh.P.astype(np.float64)
    e = P[nxt] - P
    t = e - np.sum(e * n, axis=1, keepdims=True) * n
    bad = np.linalg.norm(t, axis=1) < 1e-12
    if bad.any():
        alt = np.where(np.abs(n[bad, 0:1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        t[bad] = alt - np.sum(alt * n[bad], axis=1, keepdims=True) * n[bad]
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
    b = np.cross(n, t)
    return np.stack([t, b, n], axis=1)


def _points(mesh: Mesh):
    """Distinct (vertex, corner UV) pairs: (vertex (N,), uv (N, 2), triangles (T, 3) into them)."""
    v = mesh.triangles.reshape(-1).astype(np.int64)
    uvbits = np.ascontiguousarray(mesh.uv.reshape(-1, 2)).view(np.uint32).astype(np.int64)
    keys = np.stack([v, (uvbits[:, 0] << 32) | uvbits[:, 1]], axis=1)
    uniq, first, inv = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return uniq[:, 0], mesh.uv.reshape(-1, 2)[first], inv.reshape(-1, 3).astype(np.int32)


def _per_vertex(values: np.ndarray, pv: np.ndarray, n_vertices: int) -> np.ndarray:
    """Average point values over each vertex's points (seams: one shape per vertex), back per point."""
    cnt = np.bincount(pv, minlength=n_vertices).astype(np.float64)
    if values.ndim == 1:
        s = np.bincount(pv, weights=values, minlength=n_vertices)
        return (s / np.maximum(cnt, 1))[pv].astype(np.float32)
    out = np.stack([np.bincount(pv, weights=values[:, k], minlength=n_vertices) for k in range(values.shape[1])], 1)
    return (out / np.maximum(cnt, 1)[:, None])[pv].astype(np.float32)


def _check_pose(rest: Mesh, pose: Mesh):
    check_pose(rest, pose)


def _check_guard_count(expect: np.ndarray, density: float, prm: GroomParams, rest: Mesh):
    """The guard hairs density x rest area would grow, within the hairs limit (before any is grown)."""
    limits.check("hairs", expect.sum(), f"[guard] density = {density:g} over this skin's rest area "
                 f"({expect.sum() / density:.3g}) would grow", prm.path or rest.path or None,
                 fix="lower [guard] density (0: no guard hairs)")


def _check_grown(P: np.ndarray, what: str, prm: GroomParams, rest: Mesh):
    """Hairs grown past the world's edge (a huge length, width of a map) are the groom's fault: say so
    naming the groom file, before any file is written with them."""
    far = ~(np.abs(P) <= COORD_MAX).reshape(len(P), -1).all(axis=1)
    if far.any():
        i = int(np.flatnonzero(far)[0])
        raise InputError(f"{what} {i} grows beyond ±{COORD_MAX:g} (or not finite): check the lengths (and their "
                         "maps) and the skin's size", prm.path or rest.path or None)


def _shape(g: dict, get, vertex: np.ndarray, seed: int, streams: str = ""):
    """Effective per-point shape values after the thesis' randomness (f_r per point id)."""
    r = lambda name: f_r(vertex, seed, streams + name)  # noqa: E731
    lmax = get("length")
    length = lmax - r("length") * get("length_random") * lmax
    bend = get("bend") * (1 - r("bend") * get("bend_random"))
    twist = get("twist") * (1 - r("twist") * get("twist_random"))
    orient = get("orientation") + (r("orientation") - 0.5) * get("orientation_random")
    return length, bend, twist, orient


def _directions(g: dict, rest: Mesh, pose: Mesh, Fr, Fp, vertex, uv, comb_strength):
    """Growth and bend directions in the local frame of each point's vertex."""
    n = len(vertex)
    z0 = np.tile([0.0, 0.0, 1.0], (n, 1))
    if g["comb_normals"]:  # the animated model's own (combed) normals, seen in its local frame
        z0 = np.einsum("nij,nj->ni", Fp[vertex], pose.N[vertex].astype(np.float64))
        z0 /= np.maximum(np.linalg.norm(z0, axis=1, keepdims=True), 1e-20)
    if g["comb_map"]:
        c = _per_vertex(maps.comb_map(g["comb_map"], uv), vertex, len(rest.P)).astype(np.float64)
    else:
        c = np.broadcast_to(np.asarray(g["comb_direction"], np.float64), (n, 3))
    c = c / np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-20)
    cl = np.einsum("nij,nj->ni", Fr[vertex], c)  # the comb in the rest local frame
    ct = cl.copy()
    ct[:, 2] = 0.0                                 # its part along the skin
    w = comb_strength.astype(np.float64)[:, None]
    z = (1 - w) * z0 + w * ct
    z /= np.maximum(np.linalg.norm(z, axis=1, keepdims=True), 1e-20)
    # bend toward the comb; where the comb is along the normal, the topology tangent breaks the tie
    bend_dir = ct + np.array([0.05, 0.0, 0.0])
    return z, bend_dir


# The control file's root attribute that says its normals are the posed mesh's (files groomed before
# had the rest pose's; they still load and are lit as they say, see hairpass.render.sources)
POSED = {"normals": "posed"}


def groom(rest: Mesh, params=None, pose: Mesh | None = None) -> ControlHairs:
    """Control hairs for ``pose`` (default: the rest pose itself) of a skin groomed on ``rest``.

    rest: the t-pose: rest areas, the frames the hairs are built in.
    params: a GroomParams, a groom TOML path, a dict ``{"groom": {...}, "guard": {...}}`` or None.
    pose: an animated frame of the same topology; its normals comb the hair when ``comb_normals``.

    The surface normal saved for shading (table 5.1: "the surface normal at the base of the control
    hair; this is used for shading") is the posed mesh's own geometric normal (area-weighted, never a
    combed ``vn``), so each frame's hair is lit where the skin is then; the file says so with the root
    attribute ``normals="posed"`` (:data:`POSED`).
    """
    prm: GroomParams = load_params(params)
    g = prm.groom
    pose = rest if pose is None else pose
    _check_pose(rest, pose)
    pv, puv, tri = _points(rest)
    V = len(rest.P)

    def get(name, components=1):
        spec: MapSpec = g[name]
        vals = maps.check_range(maps.evaluate(spec, rest, pv, puv, components, name), PARAMS[name], spec, rest)
        if name in SHAPE and not spec.constant:
            vals = _per_vertex(vals, pv, V)
        return vals

    seed = g["seed"]
    length, bend, twist, orient = _shape(g, get, pv, seed)
    Fr, Fp = local_frames(rest), local_frames(pose)
    N = vertex_normals(pose.P, pose.triangles)
    z, bd = _directions(g, rest, pose, Fr, Fp, pv, puv, get("comb_strength"))
    bend_rolloff, twist_rolloff = get("bend_rolloff"), get("twist_rolloff")
    local = grow(length, bend, bend_rolloff, twist, twist_rolloff, orient, direction=z, bend_direction=bd)
    cvs = pose.P[pv][:, None, :].astype(np.float64) + np.einsum("nkj,nji->nki", local.astype(np.float64), Fp[pv])
    _check_grown(cvs, "control hair", prm, rest)

    density_pt = get("density")
    params_out = {}
    if g["save_params"]:
        params_out = {"length": length.astype(np.float32), "bend": bend.astype(np.float32),
                      "bend_rolloff": bend_rolloff, "twist": twist.astype(np.float32),
                      "twist_rolloff": twist_rolloff, "orientation": orient.astype(np.float32),
                      "direction": z.astype(np.float32), "bend_direction": bd.astype(np.float32),
                      "frame": Fp[pv].reshape(-1, 9).astype(np.float32)}
        # before the per-point randomness: gerrycurl's parameter-space mode draws each hair's own (§5.4)
        for name in ("length", "bend", "twist", "orientation"):
            params_out[f"{name}_value"] = get(name)
            params_out[f"{name}_random"] = get(f"{name}_random")
    root_colour, tip_colour = get("root_colour", 3), get("tip_colour", 3)
    ch = ControlHairs(
        triangle_id=np.arange(len(rest.triangles), dtype=np.int64),
        triangles=tri,
        density=density_pt[tri].mean(axis=1).astype(np.float32),
        rest_area=rest_areas(rest),
        cvs=cvs.astype(np.float32),
        normal=N[pv].astype(np.float32),
        uv=puv.astype(np.float32),
        root_width=get("root_width"), tip_width=get("tip_width"),
        root_colour=root_colour, tip_colour=tip_colour,
        opacity=np.stack([get("root_opacity"), get("tip_opacity")], axis=1).astype(np.float32),
        vertex=pv.astype(np.int64),
        params=params_out,
        guard=guard_hairs(rest, pose, prm, Fr, Fp, N, (root_colour[tri], tip_colour[tri])),
        meta={"seed": str(seed), "skin": rest.path, "pose": pose.path, **POSED},
    )
    return ch.validate()


def guard_hairs(rest: Mesh, pose: Mesh, prm: GroomParams, Fr=None, Fp=None, N=None,
                fur=None) -> Hairs | None:
    """Guard hairs (§2.2, §3.2): sparse, longer, coarser, straight to the curves (no interpolation).

    Count per triangle = floor(density x rest area) + 1 with probability the remainder, from the
    triangle's own stream; roots at Nalu barycentric points; same on every frame. Their colours are the
    [guard]'s, or where it gives none the fur's where each grows x its shade: ``fur`` = the [groom]'s
    (root, tip) colours at each triangle's corners, (T, 3, 3) each (a map or paint included), blended
    as the interpolated hairs' are.
    """
    q, g = prm.guard, prm.groom
    if q["density"] <= 0:
        return None
    Fr = local_frames(rest) if Fr is None else Fr
    Fp = local_frames(pose) if Fp is None else Fp
    N = vertex_normals(pose.P, pose.triangles) if N is None else N
    seed = q["seed"]
    tid = np.arange(len(rest.triangles), dtype=np.int64)
    expect = q["density"] * rest_areas(rest).astype(np.float64)
    _check_guard_count(expect, q["density"], prm, rest)
    count = np.floor(expect).astype(np.int64) + (uniform(tid + seed, "guard_count") < (expect % 1.0))
    if count.sum() == 0:
        return None
    t = np.repeat(tid, count)
    k = np.arange(len(t)) - np.repeat(np.cumsum(count) - count, count)  # index within the triangle
    ctr = key(t + seed, "guard_a").astype(np.int64) + k
    a, b = uniform(ctr, "guard_a").astype(np.float64), uniform(ctr, "guard_b").astype(np.float64)
    flip = a + b > 1
    a, b = np.where(flip, 1 - a, a), np.where(flip, 1 - b, b)
    bary = np.stack([a, b, 1 - a - b], axis=1)
    tv = rest.triangles[t].astype(np.int64)

    def lerp(arr):
        return np.einsum("hk,hk...->h...", bary, arr[tv])

    def unit(v):
        return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-20)

    # the interpolated vertex frames, re-orthonormalised
    F = lerp(Fp)
    nz = unit(F[:, 2])
    tx = unit(F[:, 0] - np.sum(F[:, 0] * nz, axis=1, keepdims=True) * nz)
    F = np.stack([tx, np.cross(nz, tx), nz], axis=1)
    Fr_i = lerp(Fr)
    n = len(t)
    ids = ctr  # per-hair counter for the shape streams
    length, bend, twist, orient = _shape(q, lambda name: np.float64(q.get(name, 0.0)), ids, seed, "guard_")
    # comb: the groom's comb seen in the (interpolated) rest frame; no vertex normals for guard hairs
    if g["comb_map"]:
        c = maps.comb_map(g["comb_map"], np.einsum("hk,hkd->hd", bary, rest.uv[t]))
    else:
        c = np.broadcast_to(np.asarray(g["comb_direction"], np.float64), (n, 3))
    c = unit(np.asarray(c, np.float64))
    ct = np.einsum("nij,nj->ni", Fr_i, c)
    ct[:, 2] = 0.0
    w = q["comb_strength"]
    z = unit((1 - w) * np.array([0.0, 0.0, 1.0]) + w * ct)
    local = grow(length, bend, q["bend_rolloff"], twist, 0.0, orient, direction=z,
                 bend_direction=ct + np.array([0.05, 0.0, 0.0]))
    root = lerp(pose.P.astype(np.float64))
    P = root[:, None, :] + np.einsum("nkj,nji->nki", local.astype(np.float64), F)
    _check_grown(P, "guard hair", prm, rest)
    if fur is None:
        fur = tuple(np.broadcast_to(np.asarray(g[k].value, np.float32), (len(rest.triangles), 3, 3))
                    for k in ("root_colour", "tip_colour"))
    colour = np.stack([np.asarray(q[k], np.float32)[None].repeat(n, 0) if q[k] is not None
                       else (np.einsum("hk,hkc->hc", bary, fur[i][t]) * q[shade]).astype(np.float32)
                       for i, (k, shade) in enumerate((("root_colour", "root_shade"), ("tip_colour", "tip_shade")))],
                      axis=1)
    hairs = Hairs(
        P=P.astype(np.float32),
        width=np.tile(np.float32([q["root_width"], q["tip_width"]]), (n, 1)),
        colour=colour,
        opacity=np.full((n, 2), q["opacity"], np.float32),
        surface_normal=unit(lerp(N.astype(np.float64))).astype(np.float32),
        surface_uv=np.einsum("hk,hkd->hd", bary, rest.uv[t]).astype(np.float32),
        triangle_id=np.full(n, -1, np.int64),
        rand=uniform(ids, "guard_length").astype(np.float32),
    )
    return hairs.validate()
