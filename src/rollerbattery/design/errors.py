"""The error of a refused design run (linear, structure and nonlinear designs alike)."""

from __future__ import annotations

__all__ = ["DesignInputError"]


class DesignInputError(ValueError):
    """A design run was refused before it started.

    Raised for a parameter outside its allowed range, an unreadable or missing file, or a checkpoint
    written for another problem. The message names the parameter (not a command-line flag) and its
    allowed range, e.g. ``popsize = 3: must be >= 5``.
    """
