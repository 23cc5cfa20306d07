"""Operating-speed study (issue 7): speed sweeps, admissible speed, sensitivity to mistuning.

* :mod:`.sweep`: :func:`~.sweep.speed_sweep` -- Max(|a|), Mean(|a|) and Gamma of several absorber designs
  at many speeds, evaluated with :class:`~rollerbattery.transit.batch.TransitBatch` in parallel threads;
  :class:`~.sweep.SweepResult` (an xarray Dataset with coords ``design``, ``speed``, ``point``).
* :mod:`.admissible`: :func:`~.admissible.admissible_speed` -- the largest speed at which a design keeps
  Max(|a|) under a limit (bracketing root search on a coarse sweep), and its gain over the uncontrolled
  battery.
* :mod:`.mistuning`: :func:`~.mistuning.mistuning_study` -- seeded random perturbations of the absorbers'
  stiffness, damping and mass; spread of Gamma and of the peak accelerations.

Every result has ``to_dict()`` (JSON-ready), ``to_netcdf(path)`` and ``plot(path=...)``.
The command-line front end is :mod:`.commands` (``rollerbattery sweep | admissible-speed | mistuning``).

The names below are imported lazily, so that the CLI can import this package before numpy (one BLAS
thread per process, as the other commands).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {"Design": "designs", "resolve_designs": "designs", "SweepResult": "sweep", "speed_sweep": "sweep",
            "parse_speeds": "sweep", "AdmissibleResult": "admissible", "admissible_speed": "admissible",
            "MistuningResult": "mistuning", "mistuning_study": "mistuning"}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
