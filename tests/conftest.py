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


def checkpoint_generation(path) -> int:
    """Generation recorded in a DE checkpoint, -1 when it is missing or unreadable (plain data only)."""
    from rollerbattery.design.evolution import read_checkpoint

    try:
        return int(read_checkpoint(path)["meta"]["generation"])
    except (OSError, ValueError, KeyError):
        return -1


def run_and_kill(cmd, checkpoint, log, at_generation: int, timeout: float = 300.0, env=None) -> int:
    """Start ``cmd``, SIGKILL it once ``checkpoint`` holds generation ``at_generation``; the generation killed at.

    Fails (with the process log) if the process ends by itself first or the generation is not reached
    within ``timeout`` seconds; never leaves the process running.
    """
    import signal
    import subprocess
    import time

    with open(log, "wb") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and proc.poll() is None:
            if Path(checkpoint).exists() and checkpoint_generation(checkpoint) >= at_generation:
                break
            time.sleep(0.01)
        assert proc.poll() is None, Path(log).read_text()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return checkpoint_generation(checkpoint)
