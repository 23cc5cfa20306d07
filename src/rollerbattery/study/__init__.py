"""Operating-speed study (docs/model.md, section "Operating speeds and the robust design"): speed sweeps,
admissible speed, sensitivity to mistuning.

* :mod:`.sweep`: :func:`~.sweep.speed_sweep` -- Max(|a|), Mean(|a|) and Gamma of several absorber designs
  at many speeds, evaluated with :class:`~rollerbattery.transit.batch.TransitBatch` in parallel threads;
  :class:`~.sweep.SweepResult` (an xarray Dataset with coords ``design``, ``speed``, ``point``).
* :mod:`.admissible`: :func:`~.admissible.admissible_speed` -- the largest speed at which a design keeps
  Max(|a|) under a limit (bracketing root search on a coarse sweep), and its gain over the uncontrolled
  battery.
* :mod:`.mistuning`: :func:`~.mistuning.mistuning_study` -- seeded random perturbations of the absorbers'
  stiffness, damping and mass; spread of Gamma and of the peak accelerations.

Every result has ``to_dict()`` (JSON-ready), ``to_netcdf(path)`` and ``plot(path=...)``. Refused input
raises ``ValueError`` (or ``ParameterError``) naming the parameter and its allowed range, e.g.
``samples = 0: allowed range is [1, 100000]``. The command-line front end is :mod:`rollerbattery.cli.study`
(``rollerbattery sweep | admissible-speed | mistuning``).

The names below are imported lazily, so that importing this package does not import numpy (one BLAS
thread per process, as the commands set it).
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
