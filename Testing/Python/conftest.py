"""VTK's test arguments for the pytest files: vtk_add_test_python (see
CMakeLists.txt) runs each file as

    python -m pytest ... test_<name>.py -D <data> [-B <baselines>] -T <temporary>

-D is the shared meshes' folder (HEXRAYCAST_DATA_DIR, which shared_data
reads), -B the baselines' folder (regression.py's), -T the folder the test
writes to: each file's temporary paths (tmp_path) lie in a folder of its own
under it, named after the file. Run by hand without them, the tests read
../shared/data and Testing/Data/Baseline and write under pytest's default
temporary folder."""

import os

import pytest

import regression


def pytest_addoption(parser):
    group = parser.getgroup("vtk", "VTK's test arguments")
    group.addoption("-D", dest="vtk_data_dir", metavar="DIR", help="the shared meshes' folder")
    group.addoption("-B", dest="vtk_baseline_dir", metavar="DIR", help="the baseline images' folder")
    group.addoption("-T", dest="vtk_temp_dir", metavar="DIR", help="the folder the tests write to")


# Before pytest's tmp_path factory reads --basetemp.
@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    data = config.getoption("vtk_data_dir")
    if data:
        os.environ["HEXRAYCAST_DATA_DIR"] = data
    baselines = config.getoption("vtk_baseline_dir")
    if baselines:
        regression.BASELINES = baselines
    temporary = config.getoption("vtk_temp_dir")
    if temporary and not config.option.basetemp:
        names = "-".join(os.path.splitext(os.path.basename(arg))[0] for arg in config.args)
        os.makedirs(temporary, exist_ok=True)
        # pytest empties its base folder first: one for each file run.
        config.option.basetemp = os.path.join(temporary, names)


# VTK's code for a test that could not run (VTK_SKIP_RETURN_CODE, which
# vtk_add_test_python gives ctest as SKIP_RETURN_CODE): a file any of whose
# tests needed an X server that was not there is reported skipped, not passed.
SKIP_RETURN_CODE = 125
NEEDS_DISPLAY = "needs an X server"
_skipped_without_display = []


def pytest_runtest_logreport(report):
    if report.skipped and NEEDS_DISPLAY in str(report.longrepr):
        _skipped_without_display.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    if exitstatus == 0 and _skipped_without_display:
        print(f"\n{len(_skipped_without_display)} tests need an X server (DISPLAY is not set): "
              f"reported skipped ({SKIP_RETURN_CODE})")
        session.exitstatus = SKIP_RETURN_CODE
