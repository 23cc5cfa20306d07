"""Conversion between the nondimensional model and SI units.

The roller-battery model (:mod:`rollerbattery.parameters`) is written in nondimensional
form. Three dimensional quantities of the hoisting beam fix every scale:

``L_b``
    beam length (m), the characteristic length;
``EI``
    beam bending stiffness (N m^2);
``rhoA``
    beam mass per unit length (kg/m).

The characteristic angular frequency is ``omega_c = sqrt(EI / (rhoA * L_b**4))`` (rad/s) and
the nondimensional time is ``tau = omega_c * t``. The derived units (the SI value of one
nondimensional unit) are

=====================  =====================================  ==========
quantity               unit                                   SI unit
=====================  =====================================  ==========
length                 ``L_b``                                m
time                   ``1 / omega_c``                        s
frequency              ``omega_c``                            Hz
angular_frequency      ``omega_c``                            rad/s
mass                   ``rhoA * L_b``                         kg
mass_per_length        ``rhoA``                               kg/m
force, tension         ``EI / L_b**2``                        N
stiffness              ``EI / L_b**3``                        N/m
damping                ``rhoA * L_b * omega_c``               N s/m
speed                  ``L_b * omega_c``                      m/s
acceleration           ``L_b * omega_c**2``                   m/s^2
angle                  ``1``                                  rad
=====================  =====================================  ==========

Frequencies: the model's ``f`` (f-bar) counts cycles per unit of ``tau``. One unit of ``tau``
lasts ``1 / omega_c`` seconds, so ``f [Hz] = f_bar * omega_c`` -- there is *no* factor
``1 / (2 pi)``: ``omega_c`` is used here as a rate (per second), not as a frequency in Hz.
Likewise an angular frequency in rad per unit ``tau`` is multiplied by ``omega_c`` to give rad/s.
Rotation angles and ratios (damping ratios ``zeta``, nonlinearity parameters ``xi``) are
dimensionless and unchanged.

The units are mutually consistent: force = mass * acceleration, damping = stiffness * time,
stiffness = mass * omega_c**2.

Examples
--------
>>> s = Scales(beam_length=3.0, bending_stiffness=2e8, mass_per_length=400.0)
>>> round(s.omega_c, 4)
78.5674
>>> round(s.to_si(0.059, "frequency"), 4)  # f-bar -> Hz
4.6355
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["QUANTITIES", "SI_UNITS", "Scales"]

SI_UNITS: dict[str, str] = {
    "length": "m",
    "time": "s",
    "frequency": "Hz",
    "angular_frequency": "rad/s",
    "mass": "kg",
    "mass_per_length": "kg/m",
    "force": "N",
    "tension": "N",
    "stiffness": "N/m",
    "damping": "N s/m",
    "speed": "m/s",
    "acceleration": "m/s^2",
    "angle": "rad",
}
"""SI unit of each convertible quantity (the keys are the names accepted by :meth:`Scales.to_si`)."""

QUANTITIES: tuple[str, ...] = tuple(SI_UNITS)
"""Names of the quantities accepted by :meth:`Scales.to_si` and :meth:`Scales.from_si`."""

_ALLOWED_RANGE = "> 0, finite"


def _checked(name: str, value: Any) -> float:
    """``value`` as a float, or an error naming the field, the value and the allowed range."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise TypeError(f"{name} = {value!r}: expected a real number (allowed range: {_ALLOWED_RANGE})")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} = {value!r}: expected a real number (allowed range: {_ALLOWED_RANGE})") from None
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"{name} = {value!r} is out of range (allowed range: {_ALLOWED_RANGE})")
    return x


@dataclass(frozen=True)
class Scales:
    """Characteristic scales of the nondimensionalization, built from the hoisting beam.

    Parameters
    ----------
    beam_length : float
        Length ``L_b`` of the hoisting beam (m); the unit of length. Must be > 0 and finite.
    bending_stiffness : float
        Bending stiffness ``EI`` of the beam (N m^2). Must be > 0 and finite.
    mass_per_length : float
        Mass per unit length ``rhoA`` of the beam (kg/m); the unit of mass per length.
        Must be > 0 and finite.

    Raises
    ------
    ValueError
        If a value is zero, negative, NaN or infinite; the message names the field, the value
        and the allowed range ``> 0, finite``.
    TypeError
        If a value is not a real number (e.g. a string or a bool).

    Notes
    -----
    The instance is immutable; the inputs are stored as Python floats.
    """

    beam_length: float
    bending_stiffness: float
    mass_per_length: float

    def __post_init__(self) -> None:
        for name in ("beam_length", "bending_stiffness", "mass_per_length"):
            object.__setattr__(self, name, _checked(name, getattr(self, name)))

    # -- derived scales ------------------------------------------------------------------------
    @property
    def omega_c(self) -> float:
        """Characteristic angular frequency ``sqrt(EI / (rhoA L_b^4))`` (rad/s)."""
        return math.sqrt(self.bending_stiffness / (self.mass_per_length * self.beam_length**4))

    @property
    def time(self) -> float:
        """Unit of time ``1 / omega_c`` (s)."""
        return 1.0 / self.omega_c

    @property
    def length(self) -> float:
        """Unit of length ``L_b`` (m)."""
        return self.beam_length

    @property
    def mass(self) -> float:
        """Unit of mass ``rhoA L_b`` (kg)."""
        return self.mass_per_length * self.beam_length

    @property
    def force(self) -> float:
        """Unit of force (and of cable tension) ``EI / L_b^2`` (N)."""
        return self.bending_stiffness / self.beam_length**2

    @property
    def stiffness(self) -> float:
        """Unit of translational stiffness ``EI / L_b^3`` (N/m)."""
        return self.bending_stiffness / self.beam_length**3

    @property
    def speed(self) -> float:
        """Unit of speed ``L_b omega_c`` (m/s)."""
        return self.beam_length * self.omega_c

    @property
    def acceleration(self) -> float:
        """Unit of acceleration ``L_b omega_c^2`` (m/s^2)."""
        return self.beam_length * self.omega_c**2

    @property
    def damping(self) -> float:
        """Unit of viscous damping coefficient ``rhoA L_b omega_c`` (N s/m)."""
        return self.mass * self.omega_c

    # -- conversion ----------------------------------------------------------------------------
    def scale(self, quantity: str) -> float:
        """SI value of one nondimensional unit of ``quantity``.

        Parameters
        ----------
        quantity : str
            One of :data:`QUANTITIES`.

        Returns
        -------
        float
            The unit in the SI unit ``SI_UNITS[quantity]`` (e.g. s for ``"time"``, Hz for
            ``"frequency"``, 1 for ``"angle"``).

        Raises
        ------
        ValueError
            If ``quantity`` is not one of :data:`QUANTITIES`; the message lists the allowed names.
        """
        if quantity in ("frequency", "angular_frequency"):
            return self.omega_c
        if quantity in ("force", "tension"):
            return self.force
        if quantity == "mass_per_length":
            return self.mass_per_length
        if quantity == "angle":
            return 1.0
        if quantity in ("length", "time", "mass", "stiffness", "damping", "speed", "acceleration"):
            return getattr(self, quantity)
        raise ValueError(f"unknown quantity {quantity!r}; allowed: {', '.join(QUANTITIES)}")

    def to_si(self, value: ArrayLike, quantity: str) -> float | np.ndarray:
        """Convert a nondimensional value to SI.

        Parameters
        ----------
        value : float or array_like
            Nondimensional value(s) of ``quantity`` (dimensionless).
        quantity : str
            One of :data:`QUANTITIES`: ``"length"``, ``"time"``, ``"frequency"`` (f-bar, cycles
            per unit nondimensional time, to Hz), ``"angular_frequency"`` (rad per unit
            nondimensional time to rad/s), ``"mass"``, ``"mass_per_length"``, ``"force"``,
            ``"tension"``, ``"stiffness"``, ``"damping"``, ``"speed"``, ``"acceleration"``,
            ``"angle"``.

        Returns
        -------
        float or numpy.ndarray
            The value in the SI unit ``SI_UNITS[quantity]`` (m, s, Hz, rad/s, kg, kg/m, N, N,
            N/m, N s/m, m/s, m/s^2 or rad). A float for scalar input, otherwise an array of the
            input's shape.

        Raises
        ------
        ValueError
            If ``quantity`` is unknown; the message lists the allowed names.
        """
        return _apply(value, self.scale(quantity), multiply=True)

    def from_si(self, value: ArrayLike, quantity: str) -> float | np.ndarray:
        """Convert an SI value to the nondimensional model.

        Parameters
        ----------
        value : float or array_like
            Value(s) of ``quantity`` in its SI unit ``SI_UNITS[quantity]`` (m, s, Hz, rad/s, kg,
            kg/m, N, N, N/m, N s/m, m/s, m/s^2 or rad).
        quantity : str
            One of :data:`QUANTITIES` (see :meth:`to_si`).

        Returns
        -------
        float or numpy.ndarray
            The nondimensional value (dimensionless; for ``"frequency"`` f-bar in cycles per unit
            nondimensional time). A float for scalar input, otherwise an array of the input's shape.

        Raises
        ------
        ValueError
            If ``quantity`` is unknown; the message lists the allowed names.
        """
        return _apply(value, self.scale(quantity), multiply=False)


def _apply(value: ArrayLike, factor: float, *, multiply: bool) -> float | np.ndarray:
    arr = np.asarray(value, dtype=float)
    out = arr * factor if multiply else arr / factor
    return float(out) if out.ndim == 0 else out
