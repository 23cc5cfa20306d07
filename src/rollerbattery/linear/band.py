"""The frequency band of the FRCs and of the linear design objective (paper Eq. 8).

Lambda (Eq. 8) integrates the acceleration FRCs from f0 to f1; the paper does not print f0 and f1.
:data:`DEFAULT_BAND` = (0.02, 0.40) cycles per unit time covers
modes 1-9 and the absorber tunings (docs/model.md, "The band"): the paper's modes span 0.059-0.315 without absorbers (Table 1) and
0.056-0.327 with them (Tables 4-5), its tunings 0.057-0.321 (Table 3). The grid is uniform,
:data:`DEFAULT_N_FREQS` = 1001 points (for the paper's Table 3 designs and the uncontrolled battery,
Lambda on it differs from that on 8001 points by at most 1.4e-6 relative; ``tests/paper/test_frc.py`` checks
0.5 %).

This module only validates and builds grids (numpy only, cheap to import); the ``frc`` and
``design-linear`` commands, :func:`~rollerbattery.linear.frc.battery_frcs`,
:class:`~rollerbattery.design.objectives.LinearAbsorberProblem` and
:func:`~rollerbattery.design.linear.design_battery` take ``band`` / ``n_freqs`` through it.
"""

from __future__ import annotations

import numpy as np

DEFAULT_BAND: tuple[float, float] = (0.02, 0.40)
"""Frequency band (f0, f1) of the FRCs and of Lambda (paper Eq. 8), cycles per unit time (docs/model.md,
"The band"; the paper does not print f0, f1)."""

DEFAULT_N_FREQS = 1001
"""Number of points of the default frequency grid on :data:`DEFAULT_BAND`."""

MAX_N_FREQS = 200_000
"""Largest number of grid points accepted by :func:`frequency_grid`."""


class FrequencyBandError(ValueError):
    """A frequency band or grid was refused.

    Parameters
    ----------
    parameter : str
        The refused parameter (``band`` or ``n_freqs``).
    value : object
        Its value.
    requirement : str
        The allowed range, e.g. ``need 0 < F0 < F1``.

    The three parameters are kept as attributes of the same names.
    """

    def __init__(self, parameter: str, value, requirement: str) -> None:
        self.parameter, self.value, self.requirement = parameter, value, requirement
        super().__init__(f"{parameter} = {value!r}: {requirement}")


def check_band(band) -> tuple[float, float]:
    """Validate a frequency band (f0, f1), cycles per unit time.

    Parameters
    ----------
    band : sequence of two floats
        Lower and upper frequency f0, f1 (the bounds of the integral of paper Eq. 8).

    Returns
    -------
    (float, float)
        ``(f0, f1)`` as floats.

    Raises
    ------
    FrequencyBandError
        Unless ``band`` is two finite numbers with 0 < f0 < f1.
    """
    try:
        f0, f1 = (float(v) for v in band)
    except (TypeError, ValueError):
        raise FrequencyBandError("band", band, "need two numbers (F0, F1)") from None
    if not (np.isfinite(f0) and np.isfinite(f1) and 0 < f0 < f1):
        raise FrequencyBandError("band", tuple(band), "need 0 < F0 < F1 (finite, cycles per unit time)")
    return f0, f1


def parse_band(text: str) -> tuple[float, float]:
    """Parse and validate a band written ``F0,F1`` (the ``--band`` option of ``frc`` / ``design-linear``).

    Parameters
    ----------
    text : str
        Two comma-separated numbers, e.g. ``"0.02,0.40"`` (cycles per unit time).

    Returns
    -------
    (float, float)
        ``(f0, f1)`` with 0 < f0 < f1.

    Raises
    ------
    FrequencyBandError
        If ``text`` is not two numbers or they violate 0 < F0 < F1.
    """
    parts = [s.strip() for s in str(text).split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        values = (float(parts[0]), float(parts[1]))
    except ValueError:
        raise FrequencyBandError("band", text, "expected F0,F1, two comma-separated numbers, e.g. 0.02,0.40") from None
    return check_band(values)


def check_n_freqs(n_freqs) -> int:
    """Validate the number of points of a frequency grid (2 .. :data:`MAX_N_FREQS`).

    Parameters
    ----------
    n_freqs : int
        Number of grid points.

    Returns
    -------
    int

    Raises
    ------
    FrequencyBandError
        Unless ``n_freqs`` is an integer in [2, MAX_N_FREQS].
    """
    if isinstance(n_freqs, bool) or not isinstance(n_freqs, (int, np.integer)) or not 2 <= n_freqs <= MAX_N_FREQS:
        raise FrequencyBandError("n_freqs", n_freqs, f"need an integer in 2..{MAX_N_FREQS}")
    return int(n_freqs)


def frequency_grid(band=None, n_freqs: int | None = None) -> np.ndarray:
    """Uniform frequency grid ``linspace(f0, f1, n_freqs)``, cycles per unit time.

    Parameters
    ----------
    band : (float, float), optional
        Band (f0, f1) with 0 < f0 < f1 (default :data:`DEFAULT_BAND`, 0.02..0.40).
    n_freqs : int, optional
        Number of points, 2..200000 (default :data:`DEFAULT_N_FREQS`, 1001).

    Returns
    -------
    ndarray, shape (n_freqs,)
        With the defaults, exactly ``np.linspace(0.02, 0.40, 1001)``.

    Raises
    ------
    FrequencyBandError
        For a bad ``band`` or ``n_freqs`` (the message names it and the allowed range).
    """
    f0, f1 = DEFAULT_BAND if band is None else check_band(band)
    n = DEFAULT_N_FREQS if n_freqs is None else check_n_freqs(n_freqs)
    return np.linspace(f0, f1, n)


__all__ = ["DEFAULT_BAND", "DEFAULT_N_FREQS", "MAX_N_FREQS", "FrequencyBandError", "check_band", "check_n_freqs",
           "frequency_grid", "parse_band"]
