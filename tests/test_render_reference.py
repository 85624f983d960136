"""The renderer against hairref, the independent reference (issue 13), at small sizes: the issue's scenes
and pixel scale, traced by the reference in a window of the frame.

Tolerances are the issue's, stated against the reference's own noise floor measured here: two seeds
at 256 jittered rays a pixel, the issue's sampling (plain jitter: its floor is the issue's 0.015 on
point 1): dense fur ≤ 1.7 × floor, sparse hair ≤ 1.2 × floor, total coverage within 1 %; the plane's
skin_shadow within 0.05 a pixel and its mean within 0.01. A sharper reference (one ray per stratum,
a floor 2.3× lower) is printed beside them: ``bench/bench_render.py`` and ``bench/bench_quality.py``
give both at full size, and docs/render.md the figures. Run with ``-s`` to see them.
"""

import pytest

from conftest import DATA
from hairref.measure import DENSE, SPARSE, measure_coverage, measure_skin_shadow

SPP = 256
DENSE_WINDOW = (176, 40, 64, 48)        # the top of Spot's head: its silhouette and mid coverage
SPARSE_WINDOW = (160, 40, 160, 120)
PLANE_WINDOW = (168, 126, 64, 48)       # the middle of the plane, covered whole


@pytest.fixture(scope="module")
def spot():
    if not DATA.is_dir():
        pytest.skip("../shared/data is not beside this checkout")
    return DATA / "spot" / "spot_triangulated.obj"


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("render_reference")


@pytest.fixture(scope="module")
def dense(work, spot):
    return measure_coverage(work, spot, groom_params=DENSE, spp=SPP, window=DENSE_WINDOW, stratified=False)


@pytest.fixture(scope="module")
def dense_strata(work, spot):
    return measure_coverage(work, spot, groom_params=DENSE, spp=SPP, window=DENSE_WINDOW)


@pytest.fixture(scope="module")
def dense_total(work, spot):
    """The whole frame, as the issue's total: one ray a pixel is plenty for a sum over 55,000 pixels
    (the two seeds' totals agree within 0.1 %), and a flattening tolerance of 1e-2 px (a third of the
    chords) moves this frame's total by 0.016 % from 1e-3 px (by 0.01 % more to 3e-4 px)."""
    return measure_coverage(work, spot, groom_params=DENSE, spp=1, tol_px=1e-2)


@pytest.fixture(scope="module")
def sparse(work, spot):
    return measure_coverage(work, spot, groom_params=SPARSE, spp=SPP, window=SPARSE_WINDOW, stratified=False)


@pytest.fixture(scope="module")
def sparse_strata(work, spot):
    return measure_coverage(work, spot, groom_params=SPARSE, spp=SPP, window=SPARSE_WINDOW)


@pytest.fixture(scope="module")
def plane(work):
    return measure_skin_shadow(work, spp=SPP, window=PLANE_WINDOW)


# the same comparisons on the built-in creature (CI has no ../shared/data): its back at Spot's density
CREATURE_DENSE = {"density": 20000.0, "length": 0.05, "seed": 3}      # ~77,000 hairs
CREATURE_SPARSE = {"density": 350.0, "length": 0.05, "seed": 3}       # ~1,400 hairs
CREATURE_DENSE_WINDOW = (232, 40, 64, 48)
CREATURE_SPARSE_WINDOW = (248, 104, 128, 96)


@pytest.fixture(scope="module")
def creature_obj(work):
    from hairpass import creature, obj

    path = work / "creature.obj"
    obj.write(path, creature.pose(creature.make(resolution=48), 1))
    return path


def show(name, f, keys):
    print(f"\n{name}: " + ", ".join(f"{k} {f[k]:.4f}" if isinstance(f[k], float) else f"{k} {f[k]}" for k in keys))


def test_the_reference_is_steady_where_it_is_compared(dense, dense_strata, dense_total, sparse, plane):
    """Not the renderer: the measurement itself. The two seeds agree on the totals within 0.5 % (1 %
    with plain jitter), and plain jitter's floor is the larger (so the tolerances below mean what the
    issue's do)."""
    assert abs(dense_total["ratio_seeds"] - 1) < 0.004
    for f in (dense, sparse):
        assert abs(f["ratio_seeds"] - 1) < 0.01
        assert 0 < f["floor"] < 0.04
    assert dense_strata["floor"] < dense["floor"]
    assert abs(plane["mean_ref2"] - plane["mean_ref"]) < 0.005
    assert 0 < plane["floor"] < 0.05 and plane["pixels"] == PLANE_WINDOW[2] * PLANE_WINDOW[3]


def test_dense_fur_coverage_within_1_7_floors(dense, dense_strata):
    show("dense fur (plain jitter, the issue's)", dense, ["mae", "floor", "mae_over_floor", "ratio", "bias_mid"])
    show("dense fur (strata)", dense_strata, ["mae", "floor", "mae_over_floor", "ratio", "bias_mid"])
    assert dense["mae"] <= 1.7 * dense["floor"]


def test_sparse_hair_coverage_within_1_2_floors(sparse, sparse_strata):
    show("sparse hair (plain jitter, the issue's)", sparse, ["mae", "floor", "mae_over_floor", "ratio", "hairs"])
    show("sparse hair (strata)", sparse_strata, ["mae", "floor", "mae_over_floor", "ratio", "hairs"])
    assert sparse["mae"] <= 1.2 * sparse["floor"]


def test_the_creature_dense_and_sparse_within_their_floors(work, creature_obj):
    """The same tolerances on the built-in creature, so that CI (no ../shared/data) runs them too."""
    dense = measure_coverage(work, creature_obj, groom_params=CREATURE_DENSE, spp=SPP, stratified=False,
                             window=CREATURE_DENSE_WINDOW, name="creature_dense")
    sparse = measure_coverage(work, creature_obj, groom_params=CREATURE_SPARSE, spp=SPP, stratified=False,
                              window=CREATURE_SPARSE_WINDOW, name="creature_sparse")
    show("creature dense", dense, ["mae", "floor", "mae_over_floor", "ratio", "bias_mid"])
    show("creature sparse", sparse, ["mae", "floor", "mae_over_floor", "ratio", "hairs"])
    assert dense["mae"] <= 1.7 * dense["floor"] and abs(dense["ratio"] - 1) <= 0.03
    assert sparse["mae"] <= 1.2 * sparse["floor"]


def test_total_coverage_within_one_percent(dense_total, dense, sparse):
    """Over the whole frame of point 1 (the issue's figure); the dense window's and the sparse
    window's totals are shown beside it."""
    show("total coverage", {"dense frame": dense_total["ratio"], "dense window": dense["ratio"],
                            "sparse window": sparse["ratio"]}, ["dense frame", "dense window", "sparse window"])
    assert abs(dense_total["ratio"] - 1) <= 0.01


def test_plane_skin_shadow_per_pixel_and_mean(plane):
    show("plane skin shadow", plane, ["mae", "floor", "mean_render", "mean_ref", "mae_blur", "floor_blur"])
    assert plane["mae"] <= 0.05
    assert abs(plane["mean_diff"]) <= 0.01
