import os
from pathlib import Path

# One BLAS thread per process, as the rollerbattery commands do (before numpy is imported): the tests
# solve many small dense problems, for which a multithreaded BLAS is several times slower on a loaded
# machine. An explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


@pytest.fixture(scope="session")
def params():
    from rollerbattery.parameters import Parameters

    return Parameters()


@pytest.fixture(scope="session")
def bare(params):
    """Parameters without absorbers (the paper's Table 1 configuration)."""
    return params.with_absorbers(None)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
