"""VTK's image comparison for the Python tests: a render window against
Testing/Data/Baseline/<name>.png."""

import os

BASELINES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Data", "Baseline")


def regression_test(window, name, output_dir):
    """vtkTesting's comparison of `window` with the baseline `name`; the
    test image (and a difference image on failure) go to `output_dir`."""
    from vtkmodules.vtkTestingRendering import vtkTesting

    testing = vtkTesting()
    for argument in ("-V", os.path.join(BASELINES, name + ".png"), "-T", str(output_dir)):
        testing.AddArgument(argument)
    testing.SetRenderWindow(window)
    return testing.RegressionTest(10.0) == vtkTesting.PASSED
