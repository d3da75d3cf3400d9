import sys
import pathlib

import pytest
from fmpy import extract, read_model_description

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fmu_helpers as H  # noqa: E402


@pytest.fixture(scope="session")
def fmu_loader(tmp_path_factory):
    """name -> H.FMU, each packaged FMU read and extracted once per session (so a rebuild of
    dist/ mid-session cannot mix versions); fails with a clear message if it was not built."""
    cache = {}

    def load(name):
        if name not in cache:
            path = H.fmu_file(name)
            if not path.is_file():
                pytest.fail(f"{path} is missing: {H.BUILD_HINT}", pytrace=False)
            md = read_model_description(str(path))
            unzipdir = extract(str(path), unzipdir=str(tmp_path_factory.mktemp(name)))
            cache[name] = H.FMU(name, str(path), md, unzipdir)
        return cache[name]

    return load


@pytest.fixture(scope="session", params=H.FMU_NAMES)
def fmu(request, fmu_loader):
    """Each of the two FMUs in turn (FMU-generic tests)."""
    return fmu_loader(request.param)


@pytest.fixture(scope="session")
def ctrl(fmu_loader):
    """The FrictionController FMU."""
    return fmu_loader("FrictionController")


# ---------------------------------------------------------------- the plant (LuGreBallScrew)
@pytest.fixture(scope="session")
def plant(fmu_loader):
    return fmu_loader("LuGreBallScrew")


@pytest.fixture(scope="session")
def fmu_path(plant):
    """The packaged plant FMU."""
    return plant.path


@pytest.fixture(scope="session")
def md(plant):
    return plant.md


@pytest.fixture(scope="session")
def unzipdir(plant):
    """The plant FMU extracted once per session."""
    return plant.unzipdir


@pytest.fixture(scope="session")
def vr(md):
    """name -> value reference"""
    return {v.name: v.valueReference for v in md.modelVariables}
