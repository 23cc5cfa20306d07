"""The inputs stage: the paper's absorber masses (Table 2) in the parameter set."""

from __future__ import annotations

from ...parameters import ABSORBER_NAMES
from ..runner import Context
from ..tables import Row, StageResult, Table


def inputs(ctx: Context) -> StageResult:
    """Table 2: the absorber masses of the parameter set beside the paper's.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from ...parameters import TABLE2_MASSES
    from ...reference import tables

    paper = tables()["table2_absorber_masses"]
    rows = [Row(f"m_{a}", paper[a], ctx.params.absorbers[a].mass if a in ctx.params.absorbers else TABLE2_MASSES[a],
                1e-9) for a in ABSORBER_NAMES]
    return StageResult(
        tables=[Table("Table 2: absorber masses", rows, paper_ref="Table 2",
                      note="An input of the model: the parameter set must carry the paper's values.")],
        data={"absorber_masses": {a: r.ours for a, r in zip(ABSORBER_NAMES, rows)}})


__all__ = ["inputs"]
