"""USD BasisCurves: schema sizes agree with what was written; round trip back to Hairs."""

import dataclasses

import numpy as np
import pytest

from hairpass import usd
from hairpass.errors import InputError
from hairpass.interpolate import interpolate, synthetic
from hairpass.model import Hairs


@pytest.fixture(scope="module")
def hairs():
    V, F = synthetic.icosphere(1)
    return interpolate(synthetic.from_mesh(V, F, density=50.0, bend=0.3))


@pytest.mark.parametrize("ext", ["usda", "usdc"])
def test_compute_data_sizes_agree_with_written_arrays(hairs, tmp_path, ext):
    from pxr import Usd, UsdGeom

    path = tmp_path / f"hair.{ext}"
    usd.write(path, hairs)
    stage = Usd.Stage.Open(str(path))
    c = UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair"))
    t = Usd.TimeCode.Default()
    n = len(hairs)
    assert c.GetTypeAttr().Get() == "cubic" and c.GetBasisAttr().Get() == "bezier"
    assert c.ComputeUniformDataSize(t) == n
    assert c.ComputeVertexDataSize(t) == len(c.GetPointsAttr().Get()) == 4 * n
    assert c.ComputeVaryingDataSize(t) == 2 * n == len(c.GetWidthsAttr().Get())
    assert c.GetWidthsInterpolation() == "varying"
    api = UsdGeom.PrimvarsAPI(c.GetPrim())
    sizes = {"varying": c.ComputeVaryingDataSize(t), "uniform": c.ComputeUniformDataSize(t)}
    for name, interp in [("displayColor", "varying"), ("displayOpacity", "varying"),
                         ("surface_normal", "uniform"), ("st", "uniform"), ("hair_rand", "uniform")]:
        pv = api.GetPrimvar(name)
        assert pv.GetInterpolation() == interp
        assert len(pv.Get()) == sizes[interp], name
    assert np.allclose(np.array(c.GetExtentAttr().Get()), hairs.bound())


def test_round_trip(hairs, tmp_path):
    path = tmp_path / "hair.usdc"
    usd.write(path, hairs)
    back = usd.read(path)
    for f in dataclasses.fields(Hairs):
        assert np.array_equal(getattr(back, f.name), getattr(hairs, f.name)), f.name


def test_errors(tmp_path):
    with pytest.raises(InputError, match="no such USD file"):
        usd.read(tmp_path / "missing.usda")
    with pytest.raises(InputError, match=".usd, .usda or .usdc"):
        usd.write(tmp_path / "x.abc", Hairs.empty())
