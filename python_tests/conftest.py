import sys
import pathlib

import pytest
from fmpy import extract, read_model_description

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fmu_helpers as H  # noqa: E402


@pytest.fixture(scope="session")
def fmu_path():
    """The packaged FMU; fails the session with a clear message if it was not built."""
    if not H.FMU_PATH.is_file():
        pytest.fail(f"{H.FMU_PATH} is missing: {H.BUILD_HINT}", pytrace=False)
    return str(H.FMU_PATH)


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    """The FMU extracted once per session."""
    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu")))


@pytest.fixture(scope="session")
def vr(md):
    """name -> value reference"""
    return {v.name: v.valueReference for v in md.modelVariables}
