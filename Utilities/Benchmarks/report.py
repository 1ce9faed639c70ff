"""What the benchmarks share: this mapper set up for one configuration and
the name of the path it took, a grid resampled for VTK's image mappers, and
printing a report and writing it where asked."""

import time

import hexraycast
from vtkmodules.vtkFiltersCore import vtkResampleToImage

# The mapper's paths by the names the benchmarks' options and rows use.
RENDER_MODES = {"default": hexraycast.vtkHexahedralRayCastMapper.DefaultRenderMode,
                "cpu": hexraycast.vtkHexahedralRayCastMapper.CPURenderMode,
                "gpu": hexraycast.vtkHexahedralRayCastMapper.GPURenderMode}

# The early termination of the mapper as created (its own default, read
# from it: the benchmarks' "as created" rows follow it).
CREATED_STOP = hexraycast.vtkHexahedralRayCastMapper().GetEarlyTerminationOpacity()


def ray_cast_mapper(grid, mode, gauss_points=None, double=False, stop=None):
    """A vtkHexahedralRayCastMapper of `grid` on the path `mode` (a key of
    RENDER_MODES) with `gauss_points` Gauss points, in double precision if
    `double`, rays stopped at opacity `stop` (for `gauss_points` and `stop`,
    the mapper's own defaults if None), its float image captured."""
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetRequestedRenderMode(RENDER_MODES[mode])
    mapper.SetInputData(grid)
    if gauss_points is not None:
        mapper.SetNumberOfGaussPoints(gauss_points)
    mapper.SetUseDoublePrecision(double)
    if stop is not None:
        mapper.SetEarlyTerminationOpacity(stop)
    mapper.CaptureFloatImageOn()
    return mapper


def make_transparent(prop, grid):
    """Sets `prop`'s scalar opacity to 0 over `grid`'s scalar range: every
    cell is then invisible, crossed without integrating, so that a frame
    costs the walk and the boundary searches alone."""
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction

    low, high = grid.GetPointData().GetScalars().GetRange()
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(low, 0.0)
    opacity.AddPoint(high, 0.0)
    prop.SetScalarOpacity(opacity)


def path_name(mapper):
    """"CPU" or "GPU", the path that drew the mapper's last frame ("?" before any)."""
    return {hexraycast.vtkHexahedralRayCastMapper.CPURenderMode: "CPU",
            hexraycast.vtkHexahedralRayCastMapper.GPURenderMode: "GPU"}.get(
                mapper.GetLastUsedRenderMode(), "?")


def resample_to_image(grid, resolution):
    """(resample, seconds): a vtkResampleToImage of `grid` on `resolution`^3
    points, updated, and the seconds its update took."""
    resample = vtkResampleToImage()
    resample.SetInputDataObject(grid)
    resample.SetSamplingDimensions(resolution, resolution, resolution)
    start = time.perf_counter()
    resample.Update()
    return resample, time.perf_counter() - start


def print_and_write(lines, output=None):
    """The report's lines, printed, and written to `output` (Markdown) if given."""
    text = "\n".join(lines) + "\n"
    print(text)
    if output:
        with open(output, "w") as out:
            out.write(text)
