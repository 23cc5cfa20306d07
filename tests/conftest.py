import os
from pathlib import Path

import numpy as np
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
