"""Integrator and output settings of a transit (:class:`Solver`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..model.contracts import StepControl

__all__ = ["Solver", "METHODS"]

METHODS = ("etd4", "bs3")
"""Available integrators (see :mod:`rollerbattery.transit.simulate`)."""


@dataclass(frozen=True)
class Solver:
    """Integrator and output settings of a transit.

    Parameters
    ----------
    method : {"etd4", "bs3"}
        Integrator (see :mod:`rollerbattery.transit.simulate`).
    rtol : float
        Relative tolerance of the local error (0 < rtol < 1).
    atol : float
        Absolute tolerance of the local error, in the units of the state (nondimensional
        displacements and velocities).
    sample_rate : float
        Recorded samples per unit nondimensional time (> 0); the accelerations, strokes,
        forces and Gamma are evaluated at these samples.
    max_step : float
        Largest step (> 0).
    max_steps : int
        Largest number of attempted steps before the run is stopped
        (:attr:`~rollerbattery.transit.status.TransitStatus.TOO_MANY_STEPS`).
    subdivisions : int
        ``etd4`` only: linear operators per cable element.
    divergence : float
        A state component beyond this magnitude counts as divergence
        (:attr:`~rollerbattery.transit.status.TransitStatus.DIVERGED`).
    """

    method: str = "etd4"
    rtol: float = 4e-3
    atol: float = 2e-6
    sample_rate: float = 20.0
    max_step: float = 1.0
    max_steps: int = 200_000
    subdivisions: int = 2
    divergence: float = 1e3

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"solver method = {self.method!r}: allowed values are {', '.join(METHODS)}")
        for name, lo, hi in (("rtol", 0.0, 1.0), ("atol", 0.0, math.inf), ("sample_rate", 0.0, 1e4),
                             ("max_step", 0.0, math.inf), ("divergence", 0.0, math.inf)):
            v = getattr(self, name)
            if not (lo < v < hi) or not math.isfinite(v):
                raise ValueError(f"solver {name} = {v!r}: must lie in ({lo}, {hi})")
        if self.max_steps < 1:
            raise ValueError(f"solver max_steps = {self.max_steps}: must be >= 1")
        if self.subdivisions < 1:
            raise ValueError(f"solver subdivisions = {self.subdivisions}: must be >= 1")

    def with_(self, **changes) -> "Solver":
        """A copy with some fields changed (validated).

        Parameters
        ----------
        **changes :
            fields to change, by name
        """
        return replace(self, **changes)

    def step_control(self, m: int) -> StepControl:
        """The error and step-size control the compiled integrators take.

        Parameters
        ----------
        m : int
            Length of the state vector (2n).

        Returns
        -------
        StepControl
            With the first trial step of the method (1e-2 for ``etd4``, 1e-3 for ``bs3``).
        """
        h_init = 1e-2 if self.method == "etd4" else 1e-3
        return StepControl(float(self.rtol), np.full(m, float(self.atol)), h_init, float(self.max_step),
                           int(self.max_steps), float(self.divergence))
