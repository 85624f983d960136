"""Mitsuba 3's whole process for bench_vs_raytracer.py: load the curves and the skin, render direct
lighting, write an EXR. Run with the benchmark's own environment (``make bench-setup``: .venv-bench),
never imported by hairpass; ``DRJIT_LIBLLVM_PATH`` must point at an LLVM >= 16 (the caller sets it).

The film is RGBA with a box filter; an ``aov`` integrator around ``direct`` adds ``cov.R``: the albedo
of the first surface a camera ray meets, 1 on hair and 0 on the skin, i.e. the hair's coverage of
the pixel with the skin holding it out, box-filtered exactly like hairpass's ``A``.

    python bench/mitsuba_render.py CURVES.txt SKIN.obj OUT.exr --spp 4 --size 1920x1080
           --camera 0,0.35,3.4 --look-at 0,0.1,0 --fov 30 --light -0.4,-1,-0.3
"""

import argparse
import time

T0 = time.perf_counter()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("curves")
    ap.add_argument("skin")
    ap.add_argument("out")
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--camera", default="0,0.35,3.4")
    ap.add_argument("--look-at", default="0,0.1,0")
    ap.add_argument("--fov", type=float, default=30.0)
    ap.add_argument("--light", default="-0.4,-1,-0.3")
    ap.add_argument("--sampler", default="independent")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()
    vec = lambda s: [float(x) for x in s.split(",")]
    w, h = (int(x) for x in a.size.split("x"))

    import mitsuba as mi

    mi.set_variant(a.variant)
    t_import = time.perf_counter()
    white = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "aov", "aovs": "cov:albedo", "img": {"type": "direct"}},
        "sensor": {"type": "perspective", "fov": a.fov, "fov_axis": "y",
                   "to_world": mi.ScalarTransform4f().look_at(origin=vec(a.camera), target=vec(a.look_at), up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"},
                            "pixel_format": "rgba", "component_format": "float32"},
                   "sampler": {"type": a.sampler, "sample_count": a.spp}},
        "hair": {"type": "bsplinecurve", "filename": a.curves, "bsdf": white},
        "skin": {"type": "obj", "filename": a.skin,
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}},
        "light": {"type": "directional", "direction": vec(a.light), "irradiance": {"type": "rgb", "value": 1.0}},
    })
    t_load = time.perf_counter()
    img = mi.render(scene)
    mi.Bitmap(img, channel_names=["R", "G", "B", "A", "cov.R", "cov.G", "cov.B"]).write(a.out)
    t_end = time.perf_counter()
    print(f"mitsuba: import {t_import - T0:.2f} s, load {t_load - t_import:.2f} s, render+write {t_end - t_load:.2f} s")


if __name__ == "__main__":
    main()
