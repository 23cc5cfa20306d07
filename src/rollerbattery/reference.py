"""The reference paper's tables, shipped with the package (nondimensional, as printed).

Frequencies are in cycles per unit nondimensional time; damping ratios in the JSON are in percent
(as printed) and are returned here as fractions where said.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

__all__ = ["MODAL_TABLES", "TRANSIT_COLUMNS", "PAPER_SPEED", "tables", "modal_table", "is_paper_speed", "transit_table"]

MODAL_TABLES = {
    "none": "table1_uncontrolled_modes",
    "paper-linear-skew": "table4_modes_with_linear_absorbers_skew",
    "paper-linear-nonsym": "table5_modes_with_linear_absorbers_nonsym",
}
"""Which paper table holds the modes of each absorber configuration."""


@lru_cache(maxsize=1)
def tables() -> dict[str, Any]:
    """All transcribed tables (the packaged copy of ``paper_tables.json``)."""
    return json.loads(resources.files("rollerbattery.data").joinpath("paper_tables.json").read_text(encoding="utf-8"))


def modal_table(absorbers: str) -> dict[str, np.ndarray] | None:
    """Paper modes for an absorber configuration: ``f``, ``zeta`` (fraction), ``M``, ``K``; None if the paper has none.

    Parameters
    ----------
    absorbers : str
        ``"none"``, ``"paper-linear-skew"`` or ``"paper-linear-nonsym"`` (keys of :data:`MODAL_TABLES`).

    Returns
    -------
    dict or None
        ``table`` (its key in the JSON) and the arrays ``f``, ``zeta``, ``M``, ``K``.
    """
    key = MODAL_TABLES.get(absorbers)
    if key is None:
        return None
    t = tables()[key]
    rows = np.array(t["rows"], dtype=float)
    cols = t["columns"]
    return {"table": key, "f": rows[:, cols.index("f")], "zeta": rows[:, cols.index("zeta_pct")] / 100.0,
            "M": rows[:, cols.index("M")], "K": rows[:, cols.index("K")]}


TRANSIT_COLUMNS = {"none": "uncontrolled", "paper-linear-nonsym": "linear", "paper-nonlinear": "nonlinear"}
"""Which column of Tables 7-8 belongs to each absorber configuration (v_T = 0.025)."""

PAPER_SPEED = 0.025
"""The vehicle speed v_T of the paper's Tables 7-8 and Figs. 16-21 (nondimensional)."""


def is_paper_speed(speed: float) -> bool:
    """Whether a speed is the paper's 0.025 (to 1e-12), i.e. whether Tables 7-8 apply.

    Parameters
    ----------
    speed : float
        Vehicle speed v_T (nondimensional).

    Returns
    -------
    bool
    """
    return abs(float(speed) - PAPER_SPEED) < 1e-12


def transit_table(absorbers: str) -> dict[str, Any] | None:
    """Paper Mean(|a|) (Table 7) and Max(|a|) (Table 8) at v_T = 0.025 for an absorber configuration.

    Parameters
    ----------
    absorbers : str
        ``"none"``, ``"paper-linear-nonsym"`` or ``"paper-nonlinear"`` (keys of
        :data:`TRANSIT_COLUMNS`).

    Returns
    -------
    dict or None
        ``points`` (names), ``mean`` and ``max`` arrays, ``column``; None if the paper has none.
    """
    col = TRANSIT_COLUMNS.get(absorbers)
    if col is None:
        return None
    t7, t8 = tables()["table7_mean_abs_acceleration_v0025"], tables()["table8_peak_abs_acceleration_v0025"]
    return {"points": list(t8["points"]), "mean": np.array(t7[col], dtype=float),
            "max": np.array(t8[col], dtype=float), "column": col, "speed": PAPER_SPEED}
