"""The speed sweep on a Dask cluster gives the local numbers."""

import numpy as np
import pytest

from rollerbattery.study.sweep import speed_sweep

distributed = pytest.importorskip("dask.distributed")


@pytest.mark.slow
def test_sweep_on_a_local_cluster_matches_threads():
    designs = "none,paper-nonlinear"
    speeds = (0.02, 0.03)
    local = speed_sweep(designs, speeds)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        remote = speed_sweep(designs, speeds, client=client)
    for var in ("Gamma", "Max", "Mean", "status"):
        np.testing.assert_array_equal(local.dataset[var].values, remote.dataset[var].values)
