"""rollerbattery: dynamics of ropeway roller batteries and design of their vibration absorbers.

The objects a user scripts with, imported lazily (``import rollerbattery`` loads neither numpy nor
the compiled model until a name is used)::

    import rollerbattery as rb

    p = rb.load_parameters()                      # defaults (or a TOML file laid over them)
    modes = rb.modal_analysis(rb.build_system(p).linearize(), 9)
    ctrl, unc = rb.battery_frcs(p, "paper-linear-skew", "skew")
    r = rb.simulate_transit(p, 0.025, rb.Solver(rtol=2e-3), absorbers="paper-nonlinear")

Everything is nondimensional; :class:`Scales` converts to and from SI. ``docs/model.md`` states
the model and ``docs/architecture.md`` the layers.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS: dict[str, tuple[str, str]] = {
    "Parameters": ("parameters", "Parameters"),
    "Absorber": ("parameters", "Absorber"),
    "ParameterError": ("parameters", "ParameterError"),
    "load_parameters": ("parameters", "load"),
    "load_absorbers": ("parameters", "load_absorbers"),
    "build_system": ("model.system", "System"),
    "modal_analysis": ("linear.modal", "modal_analysis"),
    "battery_frcs": ("linear.frc", "battery_frcs"),
    "frequency_response": ("linear.frc", "frequency_response"),
    "simulate_transit": ("transit.simulate", "simulate_transit"),
    "Solver": ("transit.simulate", "Solver"),
    "TransitBatch": ("transit.batch", "TransitBatch"),
    "design_linear": ("design.linear", "design_battery"),
    "design_structure": ("design.linear", "design_structure"),
    "design_nonlinear": ("design.nonlinear", "design_nonlinear"),
    "sweep": ("study.sweep", "speed_sweep"),
    "admissible_speed": ("study.admissible", "admissible_speed"),
    "mistuning_study": ("study.mistuning", "mistuning_study"),
    "Scales": ("units", "Scales"),
}
"""Public name -> (module below this package, attribute)."""

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
    try:
        module, attr = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
