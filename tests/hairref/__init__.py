"""hairref: an independent ray-traced reference for hair coverage and hair shadows (issue 13).

It shares no code with ``hairpass/render/``, ``hairpass/shadow/`` or ``glsl/``: its own camera, its own
Bezier flattening, exact float64 ray tests (numpy, or the same functions in one Dr.Jit kernel). It
exists to say what the renderer's passes should be, with a noise floor of its own (two seeds).

Inputs are plain arrays — hairs P (H, 4, 3) Bezier control points, width (H, 2) root/tip diameter,
opacity (H, 2), both linear in t (or a ``hairpass.model.Hairs``) — and the scene's camera numbers.

```python
from hairref import Camera, coverage, prepare, visibility, skin_shadow, Occluders, DistantLight, SpotLight
cam = Camera.make(position, look_at, up, fov, (W, H))     # or Camera.from_scene(hairpass.scene.load(p))
cov = coverage(hairs, cam, spp=256, seed=1, window=None, skin=None)   # -> Coverage: .alpha (h, w)
V = visibility(X, hairs, DistantLight(direction), eps=1e-4)            # -> (N,): 1 lit, 0 in shadow
sh = skin_shadow(hairs, cam, (V, tris), light, spp=64, seed=1)         # -> SkinShadow: .shadow, .hit
```

What is exact, and what is approximated with what bound (each module says more):

- **Hair geometry**: the tube of radius r(t) = width(t)/2 around the Bezier centre curve. A ray meets
  it where it passes within r(t) of the centre curve — the tube's exact silhouette from the ray's
  origin, camera or receiver; no projected-width formula (r·F/depth is exact only on the view axis:
  off axis a tube is up to 1/cos(angle off axis) wider, tested). The ends are cut as those of a
  ribbon facing the ray's origin (RenderMan's Curves): a ray is past the root when its closest approach
  to the root's tangent line lies behind the root; the solid tube's end discs, seen face-on where a
  hair points at the eye, are left out (≤ π r² an end).
- **Flattening** (``curves``): the polyline is within ``tol_px`` = 1e-3 px of the curve in the image
  (coverage) or 1e-2 × the hair's thinner diameter in world units (shadows) — bounds, not estimates
  (convex hull of the control points) — so a ray's distance to the axis is off by at most that; radius
  and opacity are taken at the curve's own t (the chord place mapped back through the piece's
  parameterisation, to ~1e-12). Tested: a bent, tapered, unevenly parameterised hair's area matches
  ∫ 2 r ds within 0.01 % and moves < 0.05 % from 0.1 px to 3e-4 px.
- **Opacity**: per ray, transmittance = Π(1 − opacity(t)) over the hairs it meets, each hair once (a
  hair met twice by one ray, through a loop, counts once).
- **Sampling**: one ray per stratum of an nx × ny grid (nx·ny = spp), jittered by a hash of (seed,
  pixel, sample), so a window traces exactly the full frame's samples there; box pixel filter.
  ``stratified=False``: plain uniform jitter (a noisier floor). The noise is what the noise floor —
  the MAE between two seeds, ≈ √2 × the reference's own error (tested) — measures.
- **Shadow rays** start eps = 1e-4 world units toward the light from the receiver point (a hair rooted on
  the receiver shadows the points its root covers); the receiver does not shadow itself (hair only);
  spot lights: the position only (no cone, no falloff).
- **Holdout** (``coverage(skin=...)``): a hair counts for a ray where its closest approach to the centre
  line lies nearer along the ray than the skin's hit (a root half-buried in the skin counts by its
  centre line).
"""

from .camera import Camera
from .curves import Segments, bezier, flatten
from .geometry import ray_chord, ray_triangle, ray_tube_hit
from .sampling import pixel_samples, strata
from .trace import (CameraHairs, Coverage, DistantLight, HairArrays, Occluders, SkinShadow, SpotLight,
                    coverage, light_of, mae, prepare, skin_shadow, visibility)

__all__ = ["Camera", "CameraHairs", "Coverage", "DistantLight", "HairArrays", "Occluders", "Segments",
           "SkinShadow", "SpotLight", "bezier", "coverage", "flatten", "light_of", "mae", "pixel_samples",
           "prepare", "ray_chord", "ray_triangle", "ray_tube_hit", "skin_shadow", "strata", "visibility"]
