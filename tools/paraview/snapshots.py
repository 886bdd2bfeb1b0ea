"""Snapshot PNGs of a wetsep run with ParaView.

    pvbatch tools/paraview/snapshots.py RUN.pvd OUTDIR [TIME ...]
    scripts/with_xvfb pvbatch tools/paraview/snapshots.py ...     (no display: Debian's ParaView needs X)

Loads the run's .pvd collection one part at a time (solids, fluid, walls), shows the solids as
Point Gaussian spheres of their radius coloured by class (names from the field data
class_names), the fluid as translucent points and the walls as translucent surfaces, and writes
OUTDIR/snapshot_<view>_t<time>.png for each TIME (default 0 0.3 1.0, clamped to the series; the
nearest frame is shown). Prints the time values and the point-data arrays it found.
Options: --view front|side|top|iso (default front: looking horizontally with up up on the
screen; along +y for a run with z up), --size WxH (1280x720). The views are set in the run's
case frame (e1, e2, up) as `wetsep render` sets them (docs/output.md): up is run.json's "up"
beside the .pvd, +z without it.
"""
import json
import os
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET

from paraview.simple import (ColorBy, CreateView, Delete, GetColorTransferFunction,
                             GetOpacityTransferFunction, GetScalarBar, PVDReader, Render,
                             SaveScreenshot, SetActiveView, Show, Text)

LIGHT_BLUE = [0.45, 0.70, 0.95]
DARK = [0.08, 0.08, 0.10]
CLASS_COLOURS = [[0.90, 0.55, 0.10], [0.15, 0.30, 0.70], [0.20, 0.62, 0.25], [0.80, 0.15, 0.15],
                 [0.55, 0.35, 0.72], [0.55, 0.38, 0.28], [0.90, 0.45, 0.72], [0.45, 0.45, 0.45]]
# camera direction (where it looks) and view up, in the case frame (e1, e2, up)
VIEWS = {"front": ([0, 1, 0], [0, 0, 1]), "side": ([-1, 0, 0], [0, 0, 1]),
         "top": ([0, 0, -1], [0, 1, 0]), "iso": ([1, 1, -1], [0, 0, 1])}


def run_up_axis(pvd):
    """The run's up axis as (axis index, sign): run.json's "up" ("+y", ...), else +z."""
    try:
        with open(os.path.join(os.path.dirname(os.path.abspath(pvd)), "run.json")) as f:
            name = json.load(f).get("up", "+z")
    except (OSError, ValueError):
        name = "+z"
    sign = -1 if name.startswith("-") else 1
    return "xyz".index(name.lstrip("+-")), sign


def to_world(v, up):
    """A vector given in the case frame (e1, e2, up) in world coordinates (core/up.hpp): e1 the
    first axis across up, e2 = up x e1."""
    axis, sign = up
    e1 = 1 if axis == 0 else 0
    e2 = 3 - axis - e1
    s2 = sign * (1 if (axis + 1) % 3 == e1 else -1)
    w = [0.0, 0.0, 0.0]
    w[e1], w[e2], w[axis] = v[0], s2 * v[1], sign * v[2]
    return w


def usage(message):
    sys.stderr.write(f"snapshots.py: {message}\n"
                     "usage: pvbatch snapshots.py RUN.pvd OUTDIR [TIME ...] "
                     "[--view front|side|top|iso] [--size WxH]\n")
    sys.exit(2)


def parse_args(argv):
    positional, view, size = [], "front", (1280, 720)
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("--view", "--size"):
            if i + 1 >= len(argv):
                usage(f"{a} needs a value")
            value = argv[i + 1]
            if a == "--view":
                if value not in VIEWS:
                    usage(f"unknown view '{value}'")
                view = value
            else:
                try:
                    w, h = (int(v) for v in value.lower().split("x"))
                except ValueError:
                    usage(f"--size expects WxH, not '{value}'")
                size = (w, h)
            i += 2
            continue
        positional.append(a)
        i += 1
    if len(positional) < 2:
        usage("need RUN.pvd and OUTDIR")
    try:
        times = [float(t) for t in positional[2:]] or [0.0, 0.3, 1.0]
    except ValueError as e:
        usage(f"a time is not a number ({e})")
    return positional[0], positional[1], times, view, size


def split_parts(pvd, workdir):
    """One .pvd per part (the folder of its files), with absolute paths: ParaView then reads each
    part on its own with its real times."""
    root = ET.parse(pvd).getroot()
    base = os.path.dirname(os.path.abspath(pvd))
    parts = {}
    for ds in root.iter("DataSet"):
        f = ds.get("file")
        part = os.path.dirname(f) or f"part{ds.get('part', '0')}"
        parts.setdefault(part, []).append((float(ds.get("timestep", "0")), os.path.join(base, f)))
    os.makedirs(workdir, exist_ok=True)
    files = {}
    for part, entries in parts.items():
        path = os.path.join(workdir, f"{part}.pvd")
        with open(path, "w") as out:
            out.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                      '  <Collection>\n')
            for t, f in entries:
                out.write(f'    <DataSet timestep="{t!r}" part="0" file="{f}"/>\n')
            out.write("  </Collection>\n</VTKFile>\n")
        files[part] = (path, entries[0][1])
    return files


def class_names(vtp):
    """The class names a frame's field data holds (a .vtp, or a .pvtp of a run across ranks)."""
    try:
        from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader
    except ImportError:
        return []
    r = vtkXMLPPolyDataReader() if vtp.endswith(".pvtp") else vtkXMLPolyDataReader()
    r.SetFileName(vtp)
    r.Update()
    arr = r.GetOutput().GetFieldData().GetAbstractArray("class_names")
    return [arr.GetValue(i) for i in range(arr.GetNumberOfValues())] if arr else []


def main(argv):
    pvd, outdir, wanted, view_name, size = parse_args(argv[1:])
    if not os.path.isfile(pvd):
        usage(f"no such file: {pvd}")
    os.makedirs(outdir, exist_ok=True)
    workdir = tempfile.mkdtemp(prefix="wetsep_snapshots_")
    try:
        return draw(pvd, outdir, wanted, view_name, size, split_parts(pvd, workdir))
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


def draw(pvd, outdir, wanted, view_name, size, parts):

    view = CreateView("RenderView")
    SetActiveView(view)
    view.ViewSize = list(size)
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]

    times = set()
    for part, (path, first_file) in sorted(parts.items()):
        reader = PVDReader(FileName=path)
        reader.UpdatePipelineInformation()
        steps = reader.TimestepValues
        steps = list(steps) if hasattr(steps, "__len__") else [steps]
        times.update(float(t) for t in steps)
        reader.UpdatePipeline(steps[0] if steps else 0.0)
        print(f"snapshots: {part}: {len(steps)} time values, "
              f"point arrays {sorted(reader.PointData.keys())}")
        rep = Show(reader, view)
        if part == "solids":
            rep.SetRepresentationType("Point Gaussian")
            rep.ShaderPreset = "Sphere"
            rep.ScaleByArray = 1
            rep.SetScaleArray = ["POINTS", "radius"]
            if hasattr(rep, "UseScaleFunction"):
                rep.UseScaleFunction = 0
            rep.GaussianRadius = 1.0
            ColorBy(rep, ("POINTS", "class"))
            lut = GetColorTransferFunction("class")
            names = class_names(first_file) or ["class 0"]
            lut.InterpretValuesAsCategories = 1
            lut.AnnotationsInitialized = 1
            lut.Annotations = [v for i, n in enumerate(names) for v in (str(i), n)]
            lut.IndexedColors = [c for i in range(len(names))
                                 for c in CLASS_COLOURS[i % len(CLASS_COLOURS)]]
            GetOpacityTransferFunction("class")
            rep.SetScalarBarVisibility(view, True)
            bar = GetScalarBar(lut, view)
            bar.Title = "class"
            bar.ComponentTitle = ""
            bar.TitleColor = DARK
            bar.LabelColor = DARK
            bar.WindowLocation = "Upper Right Corner"
        elif part == "fluid":
            rep.SetRepresentationType("Points")
            rep.ColorArrayName = ["POINTS", ""]
            rep.AmbientColor = LIGHT_BLUE
            rep.DiffuseColor = LIGHT_BLUE
            rep.PointSize = 2.0
            rep.Opacity = 0.3
        elif part.startswith("wall"):
            rep.SetRepresentationType("Surface")
            rep.ColorArrayName = ["POINTS", ""]
            rep.DiffuseColor = [0.55, 0.58, 0.62]
            rep.Opacity = 0.2
        else:  # boundary particles and anything else: not drawn
            rep.Visibility = 0

    series = sorted(times) or [0.0]
    print(f"snapshots: {pvd}: time values {series}")

    title = Text(Text="")
    title_rep = Show(title, view)
    title_rep.WindowLocation = "Upper Center"
    title_rep.FontSize = 24
    title_rep.Color = DARK

    direction, up = (to_world(v, run_up_axis(pvd)) for v in VIEWS[view_name])
    view.ResetCamera()
    focal = list(view.CameraFocalPoint)
    distance = 10.0 * max(view.CameraParallelScale, 0.1)
    view.CameraPosition = [focal[k] - distance * direction[k] for k in range(3)]
    view.CameraViewUp = up
    view.CameraParallelProjection = 1
    view.ResetCamera()
    view.CameraParallelScale = 1.1 * view.CameraParallelScale  # room for the title

    written = set()

    for want in wanted:
        t = min(max(want, series[0]), series[-1])
        t = min(series, key=lambda s: abs(s - t))
        if t in written:
            continue
        written.add(t)
        view.ViewTime = t
        title.Text = f"t = {t:.2f} s"
        Render(view)
        label = f"{t:.4f}".rstrip("0").rstrip(".") or "0"
        png = os.path.join(outdir, f"snapshot_{view_name}_t{label}.png")
        SaveScreenshot(png, view, ImageResolution=list(size))
        print(f"snapshots: wrote {png} (asked {want}, frame {t})")
    Delete(title)
    Delete(view)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
