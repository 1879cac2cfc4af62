import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import wmrfmu  # noqa: E402


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """The native run: header and rows of `wmr simulate`'s CSV for the circle."""
    return wmrfmu.reference_csv(wmrfmu.ROOT / "target" / "fmu-reference")
