"""pvbatch script of the ParaView plugin tests: disk_out_ref.ex2 shown with
the "Hexahedral Volume" representation, coloured by Temp.

    pvbatch [--symmetric] render_disk.py --data-dir DIR --output OUT.png
            [--plugin PATH] [--json OUT.json] [--float OUT.npy]
            [--screenshot OUT.png] [--cell-data] [--gauss N]
            [--blend MODE --iso V [V ...] --shade] [--early-termination OPACITY]

The plugin is loaded from --plugin with LoadPlugin, or else found through
PV_PLUGIN_PATH. The camera, colour map, opacity and unit distance are the
ones hexraycast.scenes gives the VTK mapper (make_camera, make_property,
data_volume's unit distance), so that the test can render the same scene in
plain VTK; the JSON file records them, with what each rank's mapper did.
"""

import argparse
import json
import os

from paraview.simple import (ColorBy, CreateView, ExodusIIReader, GetColorTransferFunction,
                             GetOpacityTransferFunction, LoadPlugin, PointDatatoCellData,
                             Render, SaveScreenshot, Show)
from paraview.modules.vtkRemotingCore import vtkProcessModule

# Imported before any client-side object is fetched, so that the mapper comes
# back as a vtkHexahedralRayCastMapper rather than its VTK base class.
import hexraycast
from hexraycast import scenes

WIDTH, HEIGHT = 400, 300
AZIMUTH, ELEVATION, ZOOM = 30.0, 20.0, 1.3
UNIT_FRACTION = 0.05  # scenes.data_volume's unit distance: 5 % of the largest extent


def global_bounds_and_range(reader, controller):
    """The mesh's bounds and Temp's range over every rank. In symmetric mode
    the script runs on each rank, where the proxy's data information is not
    gathered; each rank reduces its own piece instead."""
    from paraview.modules.vtkRemotingCore import vtkProcessModule  # noqa: F401
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkParallelCore import vtkCommunicator

    inf = float("inf")
    low, high = [inf] * 4, [-inf] * 4
    output = reader.GetClientSideObject().GetOutputDataObject(0)
    iterator = output.NewIterator()
    iterator.InitTraversal()
    while not iterator.IsDoneWithTraversal():
        block = iterator.GetCurrentDataObject()
        if block.GetNumberOfPoints() > 0:
            b = block.GetBounds()
            r = block.GetPointData().GetArray("Temp").GetRange()
            low = [min(x, y) for x, y in zip(low, (b[0], b[2], b[4], r[0]))]
            high = [max(x, y) for x, y in zip(high, (b[1], b[3], b[5], r[1]))]
        iterator.GoToNextItem()
    if controller is not None and controller.GetNumberOfProcesses() > 1:
        reduced = []
        for values, operation in ((low, vtkCommunicator.MIN_OP), (high, vtkCommunicator.MAX_OP)):
            send, receive = vtkDoubleArray(), vtkDoubleArray()
            for value in values:
                send.InsertNextValue(value)
            controller.AllReduce(send, receive, operation)
            reduced.append([receive.GetValue(i) for i in range(4)])
        low, high = reduced
    bounds = [low[0], high[0], low[1], high[1], low[2], high[2]]
    return bounds, [low[3], high[3]]


def iso_values(volume_property):
    """The iso values of the volume property the representation renders with."""
    contours = volume_property.GetIsoSurfaceValues()
    return [contours.GetValue(i) for i in range(contours.GetNumberOfContours())]


def view_lights(view):
    """The render view's switched-on lights in world coordinates, as they lit
    this frame, so that plain VTK can light the same surfaces."""
    renderer = view.GetRenderer()
    lights = []
    collection = renderer.GetLights()
    collection.InitTraversal()
    light = collection.GetNextItem()
    while light is not None:
        if light.GetSwitch():
            lights.append({
                "position": list(light.GetTransformedPosition()),
                "focal_point": list(light.GetTransformedFocalPoint()),
                "positional": bool(light.GetPositional()),
                "intensity": light.GetIntensity(),
                "diffuse": list(light.GetDiffuseColor()),
                "specular": list(light.GetSpecularColor()),
                "attenuation": list(light.GetAttenuationValues()),
                "cone_angle": light.GetConeAngle(),
                "exponent": light.GetExponent(),
            })
        light = collection.GetNextItem()
    return lights


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data-dir", required=True)
    parser.add_argument("--output", required=True)
    parser.add_argument("--plugin")
    parser.add_argument("--json")
    parser.add_argument("--float")
    parser.add_argument("--screenshot")
    parser.add_argument("--cell-data", action="store_true")
    parser.add_argument("--gauss", type=int, default=3)
    parser.add_argument("--blend", type=int, default=0, help="the mapper's blend mode")
    parser.add_argument("--iso", type=float, nargs="*", default=[], help="iso-surface values")
    parser.add_argument("--shade", action="store_true")
    parser.add_argument("--normals", type=int, default=1, help="surface normals: 1 smooth, 0 exact")
    parser.add_argument("--field", type=int, default=0, help="field model: 0 fitted, 1 isoparametric")
    parser.add_argument("--early-termination", type=float, default=None,
                        help="the representation's EarlyTerminationOpacity (default: its own)")
    parser.add_argument("--render-mode", type=int, default=0, help="0 default, 1 CPU, 2 GPU")
    args = parser.parse_args()

    pm = vtkProcessModule.GetProcessModule()
    rank, ranks = pm.GetPartitionId(), pm.GetNumberOfLocalPartitions()

    if args.plugin:
        LoadPlugin(args.plugin, remote=False, ns=globals())

    reader = ExodusIIReader(FileName=os.path.join(args.data_dir, "disk_out_ref.ex2"))
    reader.PointVariables = ["Temp", "V", "Pres"]
    reader.UpdatePipeline()
    source, association = reader, "POINTS"
    if args.cell_data:
        source, association = PointDatatoCellData(Input=reader), "CELLS"
        source.UpdatePipeline()

    bounds, scalar_range = global_bounds_and_range(reader, pm.GetGlobalController())
    extent = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
    unit_distance = UNIT_FRACTION * extent

    view = CreateView("RenderView")
    view.ViewSize = [WIDTH, HEIGHT]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0.0, 0.0, 0.0]

    display = Show(source, view)
    display.Representation = "Hexahedral Volume"
    ColorBy(display, (association, "Temp"))

    # The colour map and opacity of scenes.make_property, node for node; RGB
    # interpolation, since the mapper is linear in RGB between nodes.
    prop = scenes.make_property(scalar_range, unit_distance)
    ctf, pwf = prop.GetRGBTransferFunction(0), prop.GetScalarOpacity(0)
    lut = GetColorTransferFunction("Temp")
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ColorSpace = "RGB"
    node = [0.0] * 6
    rgb_points = []
    for i in range(ctf.GetSize()):
        ctf.GetNodeValue(i, node)
        rgb_points += node[:4]
    lut.RGBPoints = rgb_points
    opacity = GetOpacityTransferFunction("Temp")
    opacity_points = []
    node = [0.0] * 4
    for i in range(pwf.GetSize()):
        pwf.GetNodeValue(i, node)
        opacity_points += node
    opacity.Points = opacity_points
    display.LookupTable = lut
    display.ScalarOpacityFunction = opacity
    display.ScalarOpacityUnitDistance = unit_distance
    display.NumberOfGaussPoints = args.gauss
    display.HexahedralBlendMode = args.blend
    display.HexahedralIsosurfaceValues = args.iso
    display.HexahedralShade = 1 if args.shade else 0
    display.HexahedralSurfaceNormals = args.normals
    display.HexahedralFieldModel = args.field
    if args.early_termination is not None:
        display.EarlyTerminationOpacity = args.early_termination
    display.HexahedralRenderMode = args.render_mode

    # The representation gives the actor its mapper at the first render, and
    # paraview.simple resets the camera at the first render of a view: the
    # camera is set after it.
    Render(view)
    camera = scenes.make_camera(bounds, AZIMUTH, ELEVATION, ZOOM)
    view.CameraPosition = camera.GetPosition()
    view.CameraFocalPoint = camera.GetFocalPoint()
    view.CameraViewUp = camera.GetViewUp()
    view.CameraViewAngle = camera.GetViewAngle()
    view.CameraParallelProjection = 0

    actor = display.GetClientSideObject().GetActiveRepresentation().GetActor()
    mapper = actor.GetMapper()
    if args.float and isinstance(mapper, hexraycast.vtkHexahedralRayCastMapper):
        mapper.CaptureFloatImageOn()
    SaveScreenshot(args.output, view, ImageResolution=[WIDTH, HEIGHT], TransparentBackground=0)

    if args.float and isinstance(mapper, hexraycast.vtkHexahedralRayCastMapper):
        # Each rank's own image, before compositing (one file per rank).
        import numpy as np
        from hexraycast.numpy_support import image_to_rgba

        stem, ext = os.path.splitext(args.float)
        np.save(stem + (".rank%d" % rank if ranks > 1 else "") + ext,
                image_to_rgba(mapper.GetFloatImage()))

    if args.json:
        # What this rank's mapper did; each rank writes its own file.
        hexahedral = isinstance(mapper, hexraycast.vtkHexahedralRayCastMapper)
        record = {
            "rank": rank,
            "ranks": ranks,
            "mapper": mapper.GetClassName() if mapper else None,
            "bounds": bounds,
            "scalar_range": scalar_range,
            "unit_distance": unit_distance,
            "camera": {
                "position": list(camera.GetPosition()),
                "focal_point": list(camera.GetFocalPoint()),
                "view_up": list(camera.GetViewUp()),
                "view_angle": camera.GetViewAngle(),
            },
            "gauss_points": mapper.GetNumberOfGaussPoints() if hexahedral else None,
            "double_precision": bool(mapper.GetUseDoublePrecision()) if hexahedral else None,
            "packed_cells": mapper.GetMesh().GetNumberOfCells() if hexahedral else 0,
            "input_cells": (mapper.GetInput().GetNumberOfCells()
                            if hexahedral and mapper.GetInput() else 0),
            "passes": mapper.GetLastNumberOfPasses() if hexahedral else 0,
            "render_mode": mapper.GetLastUsedRenderMode() if hexahedral else None,
            "cell_data": bool(hexahedral and mapper.GetMesh().GetCellData()),
            "blend_mode": mapper.GetBlendMode() if hexahedral else None,
            "shade": bool(actor.GetProperty().GetShade()),
            "surface_normals": mapper.GetSurfaceNormalMode() if hexahedral else None,
            "field_model": mapper.GetFieldModel() if hexahedral else None,
            "iso_values": iso_values(actor.GetProperty()),
            "lights": view_lights(view),
        }
        stem, ext = os.path.splitext(args.json)
        with open(stem + (".rank%d" % rank if ranks > 1 else "") + ext, "w") as out:
            json.dump(record, out, indent=1)

    if args.screenshot:
        # The README's picture: ParaView's own background, a colour legend
        # and the orientation axes, same volume.
        view.UseColorPaletteForBackground = 1
        view.OrientationAxesVisibility = 1
        display.SetScalarBarVisibility(view, True)
        Render(view)
        SaveScreenshot(args.screenshot, view, ImageResolution=[WIDTH, HEIGHT],
                       TransparentBackground=0)


# Not sys.exit(main()): pvbatch then tears the session down out of order and
# Xlib aborts on a stale GLX context (seen with Debian's 5.11 under Xvfb).
if __name__ == "__main__":
    main()
