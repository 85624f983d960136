"""``hairpass rib SCENE.toml -o scene.rib``: the thesis' whole RIB (§3.2) for a RenderMan-compliant renderer.

Per frame: the image format, one ``DisplayChannel`` and ``Display`` per pass of DESIGN's table, the
camera, the lights, the skin as a holdout (``Matte 1``), each group of hair (one ``[hair]``, or each
``[[hair]]``, in an attribute block named by the group) as ``Procedural "RunProgram" ["gerrycurl"
"controlHairs.xml --no-guard"]`` with the group's mode keys as gerrycurl's flags and the bound of every
hair they make (:func:`hairpass.interpolate.bound`), and the guard hairs inline (they bypass the
interpolation, thesis §3.2). ``--cache`` instead writes each frame's hair once with
gerrycurl's writer to ``<output stem>.hair.####.rib`` and reads it with ``ReadArchive`` (thesis §5.3:
hair that does not move); a scene with ``[hair] rib`` reads that archive directly. Each ``[hair] curves``
file (hair from other tools) is read with ``ReadArchive`` too: a ``.rib`` file as it is, a HAIR or USD
file converted once to ``<output stem>.curves<i>[.####].rib`` (once for a still file, per frame for a
``####`` pattern). ``[hair] opacity`` scales those curves' ``Os`` as the renderer scales their opacity
(a RIB file is then converted as well, so that its ``Os`` carry the scale).

The hair shader ``hairpass_hair`` is expected to output the pass variables named in the
``DisplayChannel`` lines (RenderMan AOVs); the skin's ``hairpass_skin`` likewise.
"""

from __future__ import annotations

import argparse
import io
import logging
import os
from pathlib import Path

import numpy as np

from . import controlfile, curves, obj, rib
from . import scene as scene_mod
from .errors import InputError
from .files import atomic_path, frame_path, has_pattern, parse_frames
from .interpolate import InterpolateOptions, iter_interpolate
from .interpolate import bound as interpolate_bound
from .interpolate.cli import mode_flags
from .render.sources import frame_file, options, scale_opacity

log = logging.getLogger("hairpass.rib")


def add_arguments(p: argparse.ArgumentParser):
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", required=True, help="scene.rib (all frames in one file)")
    p.add_argument("--frames", help="frames, e.g. 1-24; each becomes a FrameBegin block")
    p.add_argument("--cache", action="store_true", help="write the hair to RIB archives and ReadArchive them")
    p.add_argument("--binary", action="store_true", help="the archives it writes (--cache, converted [hair] curves) in RIB's binary encoding")
    p.add_argument("--image", default=None, help="image name the Display lines use (default: the rib's stem)")


def _f(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.asarray(values, float).reshape(-1))


def passes(scene) -> list[tuple[str, str]]:
    """(RenderMan type, name) of every pass of DESIGN's table, in its order."""
    out = []
    for light in scene.lights:
        out += [("color", f"diffuse_{light.name}"), ("color", f"specular_{light.name}"),
                ("float", f"shadow_{light.name}")]
    out += [("color", "colour"), ("float", "depth")]
    if scene.skin:
        out += [("color", "skin")]
        out += [("float", f"skin_shadow_{light.name}") for light in scene.lights]
    return out


def camera_rib(cam) -> str:
    w, h = cam.resolution
    fov = cam.fov
    if h > w:  # RenderMan's fov spans the shorter side of the image; ours is vertical
        fov = float(np.degrees(2 * np.arctan(np.tan(np.radians(cam.fov) / 2) * w / h)))
    V = cam.view()
    # RIB matrices are row-vector (p' = p M): ours is column-vector, so M = V^T. RenderMan's camera
    # space is left-handed (looking down +z): flip z after the view.
    return (f'Projection "perspective" "fov" [{fov:.9g}]\n'
            f'Clipping {cam.near:.9g} {cam.far:.9g}\n'
            f'Scale 1 1 -1\nConcatTransform [{_f(V.T)}]\n')


def lights_rib(scene) -> str:
    lines = []
    for l in scene.lights:
        colour = _f(l.colour)
        if l.type == "distant":
            lines.append(f'LightSource "distantlight" "{l.name}" "intensity" [{l.intensity:.9g}] '
                         f'"lightcolor" [{colour}] "from" [0 0 0] "to" [{_f(l.direction)}]')
        else:
            cone = np.radians(l.cone_angle / 2)
            lines.append(f'LightSource "spotlight" "{l.name}" "intensity" [{l.intensity:.9g}] '
                         f'"lightcolor" [{colour}] "from" [{_f(l.position)}] '
                         f'"to" [{_f(l.position + l.direction)}] "coneangle" [{cone:.9g}] '
                         f'"conedeltaangle" [{np.radians(l.penumbra):.9g}]')
    return "\n".join(lines) + ("\n" if lines else "")


def skin_rib(mesh) -> str:
    tri = mesh.triangles
    return ("AttributeBegin\n"
            'Attribute "identifier" "name" ["skin"]\nSurface "hairpass_skin"\nMatte 1\n'
            f'PointsPolygons [{" ".join(["3"] * len(tri))}] [{" ".join(map(str, tri.reshape(-1)))}]\n'
            f' "P" [{_f(mesh.P)}]\n "N" [{_f(mesh.N)}]\n'
            f' "facevarying float[2] st" [{_f(mesh.uv)}]\n'
            "AttributeEnd\n")


def _rel(path: Path, base: Path) -> str:
    try:
        return os.path.relpath(path, base)
    except ValueError:
        return str(path)


def frame_rib(scene, frame: int | None, out: Path, image: str, cache: bool = False, binary: bool = False,
              written: dict | None = None) -> str:
    base = out.parent
    w, h = scene.camera.resolution
    number = 1 if frame is None else frame
    tag = "" if frame is None else f".{frame:04d}"
    s = io.StringIO()
    s.write(f"FrameBegin {number}\n")
    s.write(f"Format {w} {h} 1\n")
    s.write(f'Display "{image}{tag}.exr" "openexr" "rgba"\n')
    for kind, name in passes(scene):
        s.write(f'DisplayChannel "{kind} {name}"\n')
        s.write(f'Display "+{image}{tag}.{name}.exr" "openexr" "{name}"\n')
    s.write(camera_rib(scene.camera))
    s.write("WorldBegin\n")
    s.write(lights_rib(scene))
    if scene.skin:
        s.write(skin_rib(obj.read(frame_file(scene.skin.obj, frame))))
    for group in scene.hair_groups:
        s.write(group_rib(scene, group, frame, out, cache, binary, written))
    s.write("WorldEnd\nFrameEnd\n")
    return s.getvalue()


def raster_area(camera, box: np.ndarray) -> float:
    """The pixel area of a box's bounding rectangle on screen: RenderMan's ``detail`` of a procedural
    with this bound (what RunProgram's level of detail is picked from)."""
    corners = np.array([[box[i, 0], box[j, 1], box[k, 2], 1.0] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    c = corners @ (camera.projection() @ camera.view()).T
    w = np.maximum(c[:, 3], 1e-9)
    W, H = camera.resolution
    x = np.clip((c[:, 0] / w * 0.5 + 0.5) * W, 0, W)
    y = np.clip((c[:, 1] / w * 0.5 + 0.5) * H, 0, H)
    return float((x.max() - x.min()) * (y.max() - y.min()))


def run_program_bound(scene, group, ch) -> np.ndarray:
    """The bound written beside a group's RunProgram: every hair gerrycurl makes with the group's
    options (:func:`hairpass.interpolate.bound`); level of detail by ``lod_hairs_per_pixel`` picks its
    fraction from the detail the renderer passes, the area of the bound seen by the scene's camera
    (taken here without the level of detail's widening, which only makes it larger)."""
    opts = group.interpolation()   # the guard hairs (inline beside it) stay in the box, as in the file's bound
    if opts["lod_hairs_per_pixel"] is None:
        return interpolate_bound(ch, InterpolateOptions(**opts))
    plain = interpolate_bound(ch, InterpolateOptions(**{**opts, "lod_hairs_per_pixel": None}))
    return interpolate_bound(ch, InterpolateOptions(**opts, lod_detail=raster_area(scene.camera, plain)))


def group_rib(scene, group, frame, out: Path, cache: bool, binary: bool, written: dict) -> str:
    """One group of hair's attribute block: its name as the identifier, its control file through
    RunProgram (with its options as gerrycurl's flags and their bound) or a cached archive, its guard
    hairs inline, its curves files as archives."""
    base = out.parent
    tag = "" if frame is None else f".{frame:04d}"
    one = len(scene.hair_groups) == 1
    s = io.StringIO()
    s.write(f'AttributeBegin\nAttribute "identifier" "name" ["{group.name}"]\nSurface "hairpass_hair"\n')
    if group.rib:
        s.write(f'ReadArchive "{_rel(Path(frame_file(group.rib, frame)), base)}"\n')
    elif group.control:
        src = Path(frame_file(group.control, frame))
        ch = controlfile.read(src)
        if cache:
            archive = base / f"{out.stem}.{'hair' if one else group.name}{tag}.rib"
            rib.write(archive, iter_interpolate(ch, options(group, scene.camera, guard=False)), binary=binary)
            s.write(f'ReadArchive "{_rel(archive, base)}"\n')
        else:
            b = run_program_bound(scene, group, ch)
            flags = "".join(f" {f}" for f in mode_flags(group.interpolation()))
            s.write(f'Procedural "RunProgram" ["gerrycurl" "{_rel(src, base)} --no-guard{flags}"] '
                    f"[{_f([b[0, 0], b[1, 0], b[0, 1], b[1, 1], b[0, 2], b[1, 2]])}]\n")
        if ch.guard is not None and len(ch.guard):
            s.write(rib.to_bytes(ch.guard).decode("ascii"))
    for archive in curves_archives(scene, frame, out, binary, written, group):
        s.write(f'ReadArchive "{_rel(archive, base)}"\n')
    s.write("AttributeEnd\n")
    return s.getvalue()


def curves_archives(scene, frame, out: Path, binary: bool = False, written: dict | None = None,
                    group=None) -> list[Path]:
    """The RIB archive of each ``[hair] curves`` file of ``group`` (default: the ``[hair]``) for
    ``frame`` (see the module's docstring), written where it must be converted; ``written``
    ((path, opacity) -> archive) keeps a still file's archive across frames."""
    written = {} if written is None else written
    hair = group if group is not None else scene.hair
    prefix = "" if len(scene.hair_groups) == 1 else f"{hair.name}."
    scale = np.asarray(hair.opacity)
    tag = "" if frame is None else f".{frame:04d}"
    archives = []
    for i, pattern in enumerate(hair.curves):
        animated = has_pattern(pattern)
        src = Path(frame_path(pattern, frame) if animated else pattern)
        if (src, hair.opacity) in written:
            archives.append(written[src, hair.opacity])
            continue
        if src.suffix.lower() == ".rib" and np.all(scale == 1.0):
            if not src.is_file():
                raise InputError("no such hair curves file", src)
            archive = src
        else:
            hairs = scale_opacity(curves.load(src), hair)
            archive = out.parent / f"{out.stem}.{prefix}curves{i}{tag if animated else ''}.rib"
            rib.write(archive, hairs, binary=binary)
        written[src, hair.opacity] = archive
        archives.append(archive)
    return archives


def write(scene, out, frames=(None,), cache=False, binary=False, image=None) -> None:
    out = Path(out)
    image = image or out.stem
    written: dict = {}   # still [hair] curves files: converted once for every frame
    body = "".join(frame_rib(scene, f, out, image, cache, binary, written) for f in frames)
    head = f"##RenderMan RIB\n# hairpass rib {scene.path}\nversion 3.04\n"
    with atomic_path(out) as tmp:
        tmp.write_text(head + body)


def run(args) -> int:
    scene = scene_mod.load(args.scene)
    if not any(g.has_hair for g in scene.hair_groups):
        raise InputError("[hair] has no control, rib or curves: nothing to write", args.scene)
    frames = parse_frames(args.frames) if args.frames else [None]
    write(scene, args.output, frames, args.cache, args.binary, args.image)
    log.info("wrote %s (%d frame%s)", args.output, len(frames), "s" * (len(frames) > 1))
    return 0
