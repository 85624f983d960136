"""Issue 13's picture-quality figures for the renderer as it is, against hairref, the independent
ray-traced reference in ``tests/hairref/`` (numpy, float64; no code shared with the renderer).

Point 1 (dense fur): Spot groomed with density 20000, length 0.05, seed 3, rendered alone at 480x360
(camera (0, 0.35, 3.4) -> (0, 0.1, 0), fov 30, one distant light); the ``A`` channel against hairref's
coverage at ``--spp`` jittered rays a pixel: per-pixel MAE, the reference's noise floor (two seeds),
the total coverage ratio, the bias in mid-coverage pixels; for the defaults and for issue 13's
one-setting-at-a-time rows. Point 2 (skin shadow): a 1x1 plane groomed with density 4000, length 0.12,
length_random 0.3, widths 0.003/0.001, a distant light travelling (0.3, -1, 0.2), camera
(0, 1.6, 1.9) -> origin, 400x300: ``skin_shadow_key`` against hairref's shadow rays from the plane.

    .venv/bin/python bench/bench_quality.py [--spp 256] [--shadow-spp 256] [--only fur|shadow]
                                            [--work bench/out/quality] [--scale 1.0]

Prints figures and ratios, never asserts on time. The reference is cached in the work folder by what
it depends on (the hairs, the camera, spp, seed, window and hairref's own source), so a second run, or a
render-only change, re-traces nothing. ``--scale 0.5`` traces a centred window of half the frame's
size (the same pixels, fewer of them) for a quicker look.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from hairref.measure import (DENSE, SPARSE, measure_coverage, measure_skin_shadow)  # noqa: E402

SPOT = ROOT.parent / "shared" / "data" / "spot" / "spot_triangulated.obj"

# (label, groom, [render] keys, issue 13's figures: mae, floor, ratio, bias at mid coverage)
FUR_ROWS = [
    ("dense, defaults", DENSE, None, dict(mae=0.063, floor=0.015, ratio=0.978)),
    ("dense, segment_px = 1", DENSE, {"segment_px": 1.0}, dict(mae=0.044)),
    ("dense, segment_px = 1, min_width = 0.05", DENSE, {"segment_px": 1.0, "min_width": 0.05},
     dict(mae=0.039, floor=0.015, bias=0.034)),
    ("sparse (~2000 hairs), defaults", SPARSE, None, {}),
    ("sparse (~2000 hairs), segment_px = 1, min_width = 0.05", SPARSE, {"segment_px": 1.0, "min_width": 0.05},
     dict(mae=0.025, floor=0.024)),
]


def _window(resolution, scale):
    W, H = resolution
    if scale >= 1.0:
        return None
    w, h = max(8, int(W * scale)), max(8, int(H * scale))
    return ((W - w) // 2, (H - h) // 2, w, h)


def _fmt(x, spec=".4f"):
    return "—" if x is None else format(x, spec)


def fur(args):
    print(f"\nPoint 1: coverage (A) against hairref, Spot, 480x360, reference {args.spp} spp, seeds 1 and 2")
    print("  MAE and floor over the reference's footprint (pixels with hair in either seed, grown by 1 px);")
    print("  ratio = ΣA / ΣA_ref;")
    print("  bias = mean(A − A_ref) where 0.2 < A_ref < 0.8.  [issue 13's figures in brackets]")
    head = f"  {'row':<56} {'MAE':>7} {'floor':>7} {'MAE/floor':>9} {'ratio':>7} {'bias mid':>9}  {'render s':>8} {'ref s':>11}"
    print(head)
    out = []
    for label, groom, settings, issue in FUR_ROWS:
        t0 = time.perf_counter()
        try:
            f = measure_coverage(args.work, SPOT, groom_params=groom, render_settings=settings, spp=args.spp,
                                 window=_window((480, 360), args.scale))
        except RuntimeError as e:             # e.g. a [render] key the renderer no longer has
            print(f"  {label:<56} n/a: {e}")
            continue
        ref_s = "+".join(f"{s:.0f}" for s in f["seconds_reference"])
        print(f"  {label:<56} {f['mae']:7.4f} {f['floor']:7.4f} {f['mae_over_floor']:9.2f} {f['ratio']:7.4f} "
              f"{f['bias_mid']:+9.4f}  {f['seconds_render']:8.1f} {ref_s:>11}")
        if issue:
            fl = issue.get("floor")
            print(f"  {'':<56} [{_fmt(issue.get('mae'))} {_fmt(fl)} "
                  f"{_fmt(issue['mae'] / fl if fl else None, '.2f'):>9} {_fmt(issue.get('ratio')):>7} "
                  f"{_fmt(issue.get('bias'), '+.4f'):>9}]")
        print(f"  {'':<56} {f['hairs']} hairs; over every pixel: MAE {f['mae_all']:.4f}, floor {f['floor_all']:.4f}; "
              f"{f['footprint']} footprint px, {f['n_mid']} mid; seeds' ratio {f['ratio_seeds']:.4f}; "
              f"{f['segments']} chords, {f['pairs'] / 1e6:.0f} M ray-chord pairs a seed; "
              f"{time.perf_counter() - t0:.0f} s in all")
        out.append((label, f))
    # The floor depends on how the reference samples a pixel: one ray per stratum (16 x 16 at 256) is
    # far steadier than plain uniform jitter, the likelier pattern of the issue's ray tracer. Both
    # against the same defaults render, in the centred quarter of the frame (plain jitter is paired
    # with whole pixels, not strata: ~10 times the ray-chord pairs):
    quarter = _window((480, 360), min(args.scale, 0.5))
    for strat in (True, False):
        g = measure_coverage(args.work, SPOT, groom_params=DENSE, spp=args.spp, stratified=strat, window=quarter)
        label = f"dense, defaults, centre {quarter[2]}x{quarter[3]}, " + ("strata" if strat else "plain jitter")
        print(f"  {label:<56} {g['mae']:7.4f} {g['floor']:7.4f} {g['mae_over_floor']:9.2f} {g['ratio']:7.4f} "
              f"{g['bias_mid']:+9.4f}  {g['seconds_render']:8.1f} "
              f"{'+'.join(f'{s:.0f}' for s in g['seconds_reference']):>11}")
    return out


def shadow(args):
    print(f"\nPoint 2: skin_shadow_key of a groomed plane against hairref, 400x300, reference {args.shadow_spp} spp, "
          "seeds 1 and 2")
    print("  over the pixels the plane covers whole; blurred: Gaussian σ = 1 px of both, 3 px inside.  [issue 13]")
    t0 = time.perf_counter()
    f = measure_skin_shadow(args.work, spp=args.shadow_spp, window=_window((400, 300), args.scale))
    ref_s = "+".join(f"{s:.0f}" for s in f["seconds_reference"])
    print(f"  per-pixel MAE {f['mae']:.4f} [0.20]   the reference's floor {f['floor']:.4f}   "
          f"MAE / floor {f['mae'] / f['floor']:.2f}")
    print(f"  means: render {f['mean_render']:.4f}, reference {f['mean_ref']:.4f} (seed 2: {f['mean_ref2']:.4f}), "
          f"difference {f['mean_diff']:+.4f}   [0.746 vs 0.745]")
    print(f"  after the blur: MAE {f['mae_blur']:.4f} [0.011]   floor {f['floor_blur']:.4f}")
    print(f"  {f['hairs']} hairs, {f['pixels']} pixels; render {f['seconds_render']:.1f} s, reference {ref_s} s, "
          f"{time.perf_counter() - t0:.0f} s in all")
    # Where the means differ: the renderer's skin lookup is biased 2 x 1.5 texels toward the light
    # (≈ 3.2e-3 world units on this plane's 1024² map), so it misses the hair right at the roots,
    # which the reference's shadow rays (eps = 1e-4) see. The reference again with eps at that bias:
    g = measure_skin_shadow(args.work, spp=args.shadow_spp, window=_window((400, 300), args.scale), eps=3.2e-3)
    print(f"  diagnostic: the reference's rays starting 3.2e-3 toward the light (≈ the renderer's skin bias): "
          f"mean {g['mean_ref']:.4f} (render {g['mean_render']:.4f}, difference {g['mean_diff']:+.4f}), "
          f"MAE {g['mae']:.4f}, blurred {g['mae_blur']:.4f}")
    return f


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--spp", type=int, default=256, help="reference rays a pixel, coverage (default 256)")
    p.add_argument("--shadow-spp", type=int, default=256, help="reference rays a pixel, skin shadow (default 256)")
    p.add_argument("--only", choices=["fur", "shadow"], help="one of the two points")
    p.add_argument("--work", type=Path, default=ROOT / "bench" / "out" / "quality", help="work folder (kept)")
    p.add_argument("--scale", type=float, default=1.0, help="trace a centred window this fraction of the frame")
    args = p.parse_args(argv)
    if not SPOT.is_file():
        print(f"bench_quality: {SPOT} is missing (../shared/data beside the checkout); nothing measured")
        return 0
    args.work.mkdir(parents=True, exist_ok=True)
    from hairpass import gl

    print(f"GL_RENDERER: {gl.renderer(gl.shared_context())}")
    if args.only in (None, "fur"):
        fur(args)
    if args.only in (None, "shadow"):
        shadow(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
