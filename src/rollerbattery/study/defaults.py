"""Defaults and limits of the operating-speed study, as plain constants (no numpy: the commands read them
before they set one BLAS thread per process)."""

from __future__ import annotations

__all__ = ["DEFAULT_DESIGNS", "DEFAULT_SPEEDS", "DEFAULT_GRID", "SPEED_RANGE", "MAX_SPEEDS", "MAX_SAMPLES"]

DEFAULT_DESIGNS = "none,paper-linear-nonsym,paper-nonlinear"
"""Default designs of a sweep: the uncontrolled battery, the paper's Table 3 nonsymmetric and Table 6 designs."""

DEFAULT_SPEEDS = "0.005:0.040:0.0025"
"""Default sweep: 15 speeds from 0.005 to 0.040 (the paper studies 0.025 alone)."""

DEFAULT_GRID = "0.005:0.040:0.001"
"""Default coarse grid of the admissible-speed root search (36 speeds)."""

SPEED_RANGE = (0.0, 1.0)
"""Allowed speeds: 0 < v_T <= 1 (as ``transit --speed``)."""

MAX_SPEEDS = 2000
"""Largest number of speeds of one sweep."""

MAX_SAMPLES = 100_000
"""Largest number of random samples of one mistuning study."""
