"""Self-tests of hairref, the independent reference of issue 13 (``tests/hairref/``): invariants that make
it trustworthy on its own, before it is used to judge the renderer.

Tolerances are stated against the sampling noise measured here (stratified jitter: the relative error of
a hair's total area is ≈ 0.3 % at 256 rays a pixel for the hairs below)."""

import numpy as np
import pytest

from hairref import (Camera, DistantLight, SpotLight, coverage, flatten, mae, prepare, ray_chord,
                     ray_tube_hit, skin_shadow, visibility)
from hairref.curves import bezier
from hairref.measure import coverage_figures

CAM = Camera.make([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 30.0, (96, 72))
F = CAM.focal_px                 # 134.4 px: at depth 5, one world unit is 26.9 px


def straight(a, b, width, opacity=1.0):
    """One straight hair from a to b (its control points evenly spaced)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    P = a + np.linspace(0, 1, 4)[:, None] * (b - a)
    return P[None], np.array([[width, width]], float), np.array([[opacity, opacity]], float)


def random_hairs(n, seed=0, depth=5.0, spread=1.2, length=0.5, width=0.012):
    """n curved hairs in front of CAM, about 3-13 px long and 0.3 px wide."""
    rng = np.random.default_rng(seed)
    root = np.stack([rng.uniform(-spread, spread, n), rng.uniform(-0.9 * spread, 0.9 * spread, n),
                     rng.uniform(-0.5, 0.5, n)], 1)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    bend = rng.normal(size=(n, 3)) * 0.4
    t = np.linspace(0, 1, 4)[None, :, None]
    P = root[:, None] + length * (t * d[:, None] + t ** 2 * bend[:, None])
    return P, np.tile([width, width / 4], (n, 1)), np.ones((n, 2))


# ------------------------------------------------------------------------------------ the pieces

def test_ray_chord_is_the_closest_approach():
    """Ericson's closest points of ray span and chord against a brute-force search of both parameters
    (a 201 x 201 grid, then a finer one around its best)."""
    rng = np.random.default_rng(1)
    n = 150
    o = rng.normal(size=(n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    A = o + rng.normal(size=(n, 3)) * 2
    B = A + rng.normal(size=(n, 3)) * rng.uniform(0.01, 1.5, (n, 1))
    s_lo, s_hi = rng.uniform(0, 0.5, n), rng.uniform(1, 4, n)
    dist2, s, t = ray_chord(o, d, s_lo, s_hi, A, B)
    g = np.linspace(0, 1, 201)
    for i in range(n):
        best, (S, T) = np.inf, (s_lo[i] + (s_hi[i] - s_lo[i]) * g, g)
        for _ in range(3):
            pr = o[i] + S[:, None] * d[i]
            pc = A[i] + T[:, None] * (B[i] - A[i])
            D = ((pr[:, None] - pc[None]) ** 2).sum(-1)
            j, k = np.unravel_index(D.argmin(), D.shape)
            best = min(best, D[j, k])
            ds, dt = 4 * (S[1] - S[0]), 4 * (T[1] - T[0])
            S = np.clip(np.linspace(S[j] - ds, S[j] + ds, 81), s_lo[i], s_hi[i])
            T = np.clip(np.linspace(T[k] - dt, T[k] + dt, 81), 0, 1)
        assert dist2[i] <= best + 1e-12, i          # never worse than any pair searched
        assert best - dist2[i] <= 1e-8 * (1 + best), (i, best, dist2[i])
        assert s_lo[i] - 1e-12 <= s[i] <= s_hi[i] + 1e-12 and 0 <= t[i] <= 1


def test_flattening_bound_holds_on_the_true_curve():
    """Every point of the curve (2000 per hair) lies within the tolerance of the polyline, in 3-D and in
    the image; the bound reported per chord is never exceeded."""
    P, width, op = random_hairs(40, seed=2)
    for tol, project in ((1e-4, None), (1e-3, CAM.image)):
        X = CAM.to_camera(P) if project is not None else P
        seg = flatten(X, width, op, tol, project=None if project is None else CAM.image_components)
        assert seg.chord_error.max() <= tol
        t = np.linspace(0, 1, 2000)
        for h in range(len(P)):
            c = bezier(X[h][None], t)
            m = seg.hair == h
            a, b = seg.A[m], seg.B[m]
            if project is not None:
                c, a, b = project(c), project(a), project(b)
            e = b - a
            u = np.clip(((c[:, None] - a[None]) * e[None]).sum(-1) / (e * e).sum(-1)[None], 0, 1)
            dist = np.linalg.norm(c[:, None] - (a[None] + u[..., None] * e[None]), axis=-1).min(1)
            assert dist.max() <= tol * (1 + 1e-9), (h, dist.max(), tol)


def test_ray_tests_match_brute_force_on_a_curved_tapered_hair():
    """Per ray, the reference's verdict equals a brute-force one (the distance from the ray to 20,000
    points of the true curve against r(t) there), except for rays within the flattening tolerance of
    the silhouette's edge or near the ends (where the brute force has round caps)."""
    P, width, op = random_hairs(1, seed=5, width=0.05)
    ch = prepare((P, width, op), CAM)
    rng = np.random.default_rng(3)
    lo, hi = ch.lo.min(0), ch.hi.max(0)
    xy = rng.uniform(lo, hi, (6000, 2))
    d = CAM.camera_directions(xy[:, 0], xy[:, 1])
    seg = ch.seg
    inside = np.zeros(len(d), bool)
    for k in range(len(seg)):
        h, _, _ = ray_tube_hit(np.zeros((1, 3)), d, 0.0, np.inf, seg, np.full(len(d), k))
        inside |= h
    t = np.linspace(0, 1, 8000)
    C = bezier(CAM.to_camera(P)[0][None], t)
    r = 0.5 * (width[0, 0] + t * (width[0, 1] - width[0, 0]))
    # distance from each ray (through the origin) to each curve point, relative to r there
    excess, k_best = np.empty(len(d)), np.empty(len(d), int)
    for a in range(0, len(d), 500):
        proj = d[a:a + 500] @ C.T
        e = np.sqrt(np.maximum((C * C).sum(1)[None] - proj ** 2, 0)) - r[None]
        excess[a:a + 500], k_best[a:a + 500] = e.min(1), e.argmin(1)
    tol_world = 1e-3 * np.linalg.norm(C, axis=1).max() / F * 1.1
    clear = (np.abs(excess) > 3 * tol_world) & (t[k_best] > 0.02) & (t[k_best] < 0.98)
    assert clear.sum() > 4500
    brute = excess <= 0
    assert np.array_equal(inside[clear], brute[clear]), int((inside[clear] != brute[clear]).sum())
    assert brute.sum() > 300


# ------------------------------------------------------------------------------------ coverage

def test_straight_hair_covers_its_projected_area_with_flat_ends():
    """A 40 x 2 px hair through the image centre, across the view: Σα = length × width (80 px²), within
    1 % (the noise is ≈ 0.2 % here); round ends would add π r² ≈ 3.1 px² (4 %)."""
    w = 2.0 * 5.0 / F
    P, width, op = straight([-20 * 5 / F, 0.013, 0.0], [20 * 5 / F, 0.013, 0.0], w)
    for seed in (1, 2):
        a = coverage((P, width, op), CAM, spp=256, seed=seed).alpha.sum()
        assert abs(a / 80.0 - 1) < 0.01, a


def test_curved_tapered_hair_converges_to_its_area():
    """A bent hair tapered 4:1 with its control points bunched toward the root (its speed along t far
    from uniform), seen by a long lens (at most 1.5° off axis, so the small-angle area ∫ 2 r(t) ds
    holds to 0.03 %): the traced area is that integral within 0.4 %, and it does not move as the
    flattening tolerance goes from 0.1 px to 3e-4 px (chords much shorter than the radius: their joints
    and the flat ends do not grow the hair)."""
    cam = Camera.make([0.0, 0.0, 40.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 4.0, (96, 72))
    scale = cam.focal_px / 40.0
    P = np.array([[[-0.8, -0.5, 0], [-0.7, -0.2, 0], [-0.5, 0.1, 0], [0.9, 0.5, 0]]])
    w = np.array([[0.06, 0.015]])
    t = np.linspace(0, 1, 200001)
    C = bezier(P[0][None], t)
    r = 0.5 * (w[0, 0] + t * (w[0, 1] - w[0, 0]))
    ds = np.linalg.norm(np.diff(C, axis=0), axis=1)
    want = np.sum((r[1:] + r[:-1]) * ds) * scale ** 2
    got = {tol: np.mean([coverage((P, w, 1.0), cam, spp=256, seed=s, tol_px=tol).alpha.sum() for s in (1, 2, 3)])
           for tol in (1e-1, 1e-3, 3e-4)}
    print(f"area: integral {want:.3f} px², traced " + ", ".join(f"{a:.3f} (tol {k:g} px)" for k, a in got.items()))
    assert abs(got[1e-3] / want - 1) < 0.004
    assert abs(got[1e-1] / got[3e-4] - 1) < 0.002 and abs(got[1e-3] / got[3e-4] - 1) < 0.001


@pytest.mark.parametrize("angle", [37.0, 90.0, 151.0])
def test_hair_at_any_angle_through_the_centre(angle):
    """Turned in the image plane about the view axis, the same hair keeps its area: length × width."""
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    half = 18 * 5 / F
    w = 1.3 * 5 / F
    P, width, op = straight([-half * c + 0.01, -half * s + 0.02, 0], [half * c + 0.01, half * s + 0.02, 0], w)
    a = coverage((P, width, op), CAM, spp=256, seed=4).alpha.sum()
    assert abs(a / (36 * 1.3) - 1) < 0.012, a


def test_off_axis_hair_is_the_exact_tube_silhouette():
    """A vertical hair at x = a, depth 5 (tan 13.5° off axis) is seen sqrt(1 + (a/z)²) = 1.028 wider than
    r·F/depth says — the exact silhouette of a thin tube (the distance from the ray to the axis,
    |z u − a| / sqrt(1 + u²), is r where |u − a/z| = (r/z) sqrt(1 + u²)). The reference gets the exact
    figure within 0.8 % and is 2.8 % off the small-angle one."""
    a_x, z, half, w = 1.2, 5.0, 0.6, 2.0 * 5.0 / F
    P, width, op = straight([a_x, -half, 0], [a_x, half, 0], w)
    got = np.mean([coverage((P, width, op), CAM, spp=256, seed=s).alpha.sum() for s in (1, 2)])
    small_angle = (2 * half / z) * (w / z) * F ** 2
    exact = small_angle * np.sqrt(1 + (a_x / z) ** 2)
    assert abs(got / exact - 1) < 0.008, (got, exact)
    assert got / small_angle - 1 > 0.02


def test_opacity_scales_coverage_exactly():
    P, width, _ = random_hairs(30, seed=7)
    a1 = coverage((P, width, 1.0), CAM, spp=64, seed=3).alpha
    a5 = coverage((P, width, 0.5), CAM, spp=64, seed=3).alpha
    # one hair per sample gives exactly half; where two overlap, 1 - 0.25 instead of 1: never more than half
    single = coverage((P[:1], width[:1], 0.5), CAM, spp=64, seed=3).alpha
    assert np.allclose(single, 0.5 * coverage((P[:1], width[:1], 1.0), CAM, spp=64, seed=3).alpha)
    assert np.all(a5 <= 0.5 * a1 * 1.5 + 1e-12) and np.all(a5 >= 0.5 * a1 - 1e-12)


def test_overlapping_hairs_give_the_union_not_the_sum():
    """Two hairs exactly on top of each other cover what one does; at opacity 0.5 they leave 1/4 of the
    light (1 − 0.25 = 0.75 of one opaque hair); two crossing at right angles cover A1 + A2 − w1·w2."""
    w = 1.5 * 5 / F
    P, width, op = straight([-0.6, 0.013, 0], [0.6, 0.013, 0], w)
    one = coverage((P, width, op), CAM, spp=64, seed=2).alpha
    two = coverage((np.concatenate([P, P]), np.concatenate([width, width]), np.concatenate([op, op])),
                   CAM, spp=64, seed=2).alpha
    assert np.array_equal(one, two)
    half = coverage((np.concatenate([P, P]), np.concatenate([width, width]), np.full((2, 2), 0.5)),
                    CAM, spp=64, seed=2).alpha
    assert np.allclose(half, 0.75 * one)
    Q, _, _ = straight([0.011, -0.6, 0], [0.011, 0.6, 0], w)
    cross = coverage((np.concatenate([P, Q]), np.concatenate([width, width]), np.ones((2, 2))),
                     CAM, spp=256, seed=2).alpha.sum()
    L, W = 1.2 * F / 5, w * F / 5
    assert abs(cross / (2 * L * W - W * W) - 1) < 0.01, cross


def test_window_traces_the_full_frames_samples():
    P, width, op = random_hairs(60, seed=8)
    full = coverage((P, width, op), CAM, spp=16, seed=5).alpha
    crop = coverage((P, width, op), CAM, spp=16, seed=5, window=(21, 13, 40, 33)).alpha
    assert np.array_equal(crop, full[13:46, 21:61])


def test_noise_floor_halves_with_four_times_the_rays():
    """Plain uniform jitter: four times the rays halve the two-seed MAE (Monte Carlo's 1/sqrt(N): 0.5).
    Stratified jitter (the default) does better on edges (N^-3/4 would give 0.35) and starts lower."""
    hairs = random_hairs(300, seed=9)
    floor = {}
    for strat in (False, True):
        for spp in (16, 64):
            a, b = (coverage(hairs, CAM, spp=spp, seed=s, stratified=strat).alpha for s in (1, 2))
            floor[strat, spp] = mae(a, b)
    plain, strat = floor[False, 64] / floor[False, 16], floor[True, 64] / floor[True, 16]
    print(f"noise floor, plain jitter 16 / 64 spp: {floor[False, 16]:.5f} / {floor[False, 64]:.5f} "
          f"(ratio {plain:.3f}); stratified: {floor[True, 16]:.5f} / {floor[True, 64]:.5f} (ratio {strat:.3f})")
    assert 0.42 < plain < 0.58
    assert 0.2 < strat < 0.5 and floor[True, 64] < 0.75 * floor[False, 64]


def test_plain_jitter_sees_the_same_coverage():
    """Unstratified, the same hair still covers its area (the sampling changes the noise, not the mean)."""
    w = 2.0 * 5.0 / F
    P, width, op = straight([-20 * 5 / F, 0.013, 0.0], [20 * 5 / F, 0.013, 0.0], w)
    a = np.mean([coverage((P, width, op), CAM, spp=256, seed=s, stratified=False).alpha.sum() for s in (1, 2, 3)])
    assert abs(a / 80.0 - 1) < 0.012, a


def test_the_reported_floor_is_the_two_seed_mae_and_sqrt2_times_the_own_error():
    """``coverage_figures``' floor is the MAE between the two seeds' images (what the reports print), and
    it is ≈ √2 × the reference's own error against a converged run (1024 rays a pixel), as for
    independent Gaussian errors — so 'error ≤ k × floor' tolerances mean what they say."""
    hairs = random_hairs(300, seed=10)
    a, b = (coverage(hairs, CAM, spp=64, seed=s).alpha for s in (1, 2))
    truth = coverage(hairs, CAM, spp=1024, seed=3).alpha
    f = coverage_figures(a, a, b)
    assert f["floor_all"] == mae(a, b) and f["mae_all"] == 0.0
    own = 0.5 * (mae(a, truth) + mae(b, truth))
    print(f"floor {mae(a, b):.5f}, own error {own:.5f} (1024-spp truth), ratio {mae(a, b) / own:.3f}")
    assert 1.2 < mae(a, b) / own < 1.65


def test_skin_holds_hair_out():
    """A quad between the eye and the left half of a hair hides that half; one behind it changes nothing."""
    w = 1.5 * 5 / F
    P, width, op = straight([-0.6, 0.013, 0], [0.6, 0.013, 0], w)
    front = (np.array([[-1.0, -0.5, 1.0], [0.0, -0.5, 1.0], [0.0, 0.5, 1.0], [-1.0, 0.5, 1.0]]),
             np.array([[0, 1, 2], [0, 2, 3]]))
    behind = (front[0] - [0, 0, 2.0], front[1])
    free = coverage((P, width, op), CAM, spp=16, seed=1).alpha
    held = coverage((P, width, op), CAM, spp=16, seed=1, skin=front).alpha
    assert np.array_equal(coverage((P, width, op), CAM, spp=16, seed=1, skin=behind).alpha, free)
    edge = int(np.floor(CAM.image(CAM.to_camera(np.array([0.0, 0, 1.0])))[0]))   # the quad's edge
    assert held[:, :edge].sum() == 0 and np.array_equal(held[:, edge + 1:], free[:, edge + 1:])


# ---------------------------------------------------------------------------------------- shadows

def slab(layers, extent=1.5):
    """Layers of parallel straight hairs: (height, axis 'x' or 'z', spacing, width, opacity)."""
    Ps, ws, os_ = [], [], []
    for y, axis, s, w, a in layers:
        offs = np.arange(-extent, extent, s) + 0.0123
        t = np.linspace(-extent - 1, extent + 1, 4)
        P = np.zeros((len(offs), 4, 3))
        P[..., 1] = y
        along, across = (0, 2) if axis == "x" else (2, 0)
        P[..., along] = t
        P[..., across] = offs[:, None]
        Ps.append(P), ws.append(np.full((len(offs), 2), w)), os_.append(np.full((len(offs), 2), a))
    return np.concatenate(Ps), np.concatenate(ws), np.concatenate(os_)


def grid_points(n=400, half=0.5, seed=0):
    """n² stratified jittered points on y = 0 over [-half, half]²."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n)[:, None] + rng.uniform(size=(n, n))) / n
    h = (np.arange(n)[None, :] + rng.uniform(size=(n, n))) / n
    return np.stack([(2 * g - 1).ravel() * half, np.zeros(n * n), (2 * h - 1).ravel() * half], 1)


def test_shadow_through_a_known_slab_with_an_oblique_light():
    """Crossed layers of hair above a plane, a distant light travelling (0.3, −1, 0.4): mean visibility =
    Π over layers of (1 − α·(w/s)·sqrt(1 + (m_across / m_y)²)) — a tube's shadow band on the plane is
    its diameter divided by the cosine between the plane and the light in the plane across the hair.
    The layers cross at right angles, so their coverages are independent; over whole periods the
    fraction is exact up to the points' jitter."""
    layers = [(0.6, "x", 0.08, 0.02, 0.6), (0.4, "z", 0.05, 0.01, 1.0), (0.2, "x", 0.0625, 0.015, 0.5)]
    L = np.array([0.3, -1.0, 0.4])
    m = -L / np.linalg.norm(L)
    want = 1.0
    for y, axis, s, w, a in layers:
        across = m[2] if axis == "x" else m[0]
        want *= 1 - a * (w / s) * np.sqrt(1 + (across / m[1]) ** 2)
    X = grid_points(400, half=0.5)      # 1.0 is a whole number of periods of 0.08, 0.05 and 0.0625
    V = visibility(X, slab(layers), DistantLight(L))
    print(f"slab: mean V {V.mean():.5f}, formula {want:.5f}")
    assert abs(V.mean() - want) < 0.003


def test_spot_light_magnifies_the_shadow():
    """A hair of width w at height h under a spot light at height H shadows the points within
    (w/2)·H/(H − h) of the line under it (the light's perspective): inside by 2 % shadowed, outside lit.
    A spot light very far away gives the distant light's shadow."""
    w, h, H, z0 = 0.01, 0.3, 1.0, 0.05
    P, width, op = straight([-2.0, h, z0], [2.0, h, z0], w)
    zc = z0 * H / (H - h)                # the shadow's centre line
    half = 0.5 * w * H / (H - h)
    z = zc + np.linspace(-2 * half, 2 * half, 401)
    X = np.stack([np.zeros_like(z), np.zeros_like(z), z], 1)
    V = visibility(X, (P, width, op), SpotLight(np.array([0.0, H, 0.0])))
    off = np.abs(z - zc) / half
    assert np.all(V[off < 0.98] == 0) and np.all(V[off > 1.02] == 1)
    pts = grid_points(200, half=0.3)
    hairs = slab([(0.3, "x", 0.05, 0.01, 1.0)])
    far = visibility(pts, hairs, SpotLight(np.array([0.0, 1e5, 0.0])))
    near = visibility(pts, hairs, DistantLight(np.array([0.0, -1.0, 0.0])))
    assert np.mean(far != near) < 1e-3


def test_eps_only_skips_the_start_of_the_shadow_ray():
    """A hair touching the receiver point: it shadows the point while eps is smaller than the distance
    its tube runs along the ray, not once eps passes it."""
    w = 0.01
    P, width, op = straight([-1.0, 0.004, 0.0], [1.0, 0.004, 0.0], w)   # tube from y = -0.001 to 0.009
    X = np.array([[0.0, 0.0, 0.0]])
    light = DistantLight(np.array([0.0, -1.0, 0.0]))
    assert visibility(X, (P, width, op), light, eps=1e-4)[0] == 0
    assert visibility(X, (P, width, op), light, eps=0.02)[0] == 1


def test_skin_shadow_of_a_slab_on_a_plane():
    """Looking down at a plane under one layer of hair: every pixel is on the plane, the mean shadow is the
    slab's w/s, and a pixel the plane's edge cuts reports the fraction of its samples on it."""
    cam = Camera.make([0.0, 3.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 20.0, (64, 48))
    Fc = cam.focal_px
    edge_x = (20.3 - 32) * 3.0 / Fc           # the plane ends 0.3 px into pixel column 20
    V = np.array([[edge_x, 0, -2], [2, 0, -2], [2, 0, 2], [edge_x, 0, 2.0]])
    T = np.array([[0, 1, 2], [0, 2, 3]])
    hairs = slab([(0.3, "z", 0.05, 0.01, 1.0)], extent=3.0)
    sh = skin_shadow(hairs, cam, (V, T), DistantLight(np.array([0.0, -1.0, 0.0])), spp=64, seed=1)
    assert np.all(sh.hit[:, 21:] == 1) and np.all(sh.hit[:, :20] == 0)
    assert abs(sh.hit[:, 20].mean() - 0.7) < 0.02
    assert abs(sh.shadow[:, 21:].mean() - 0.2) < 0.01, sh.shadow[:, 21:].mean()


def test_numpy_and_drjit_backends_agree(monkeypatch):
    """The two backends run the same test on the same pairs: the same coverage and visibility (Dr.Jit may
    fuse a multiply-add, which could only flip a ray lying ~1e-16 from an edge)."""
    import hairref.pairs as pairs

    if pairs.backend() != "drjit":
        pytest.skip("Dr.Jit's LLVM backend is not available here")
    hairs = random_hairs(200, seed=11)
    layers = slab([(0.3, "x", 0.05, 0.01, 0.7)])
    X = grid_points(100, half=0.4)
    light = DistantLight(np.array([0.2, -1.0, 0.1]))
    got = {}
    for be in ("drjit", "numpy"):
        monkeypatch.setenv("HAIRREF_BACKEND", be)
        got[be] = (coverage(hairs, CAM, spp=16, seed=1).alpha, visibility(X, layers, light),
                   coverage(hairs, CAM, spp=16, seed=1, stratified=False).alpha)
    for k in (0, 2):
        diff = np.abs(got["drjit"][k] - got["numpy"][k])
        assert diff.max() <= 1 / 16 and diff.mean() < 1e-6
    assert np.mean(got["drjit"][1] != got["numpy"][1]) < 1e-4
