"""Reproduction report (so far: the modal analyses of Tables 1, 4, 5 and Figs. 5-7).

Writes tables with the paper's value, ours and the difference into ``summary.md``; the data into
netCDF files; the figures as PNG. Issue 6 extends this to the full HTML report.
"""

from __future__ import annotations

import platform
import subprocess
import time
from importlib.metadata import version
from pathlib import Path

from . import parameters as _params
from .reference import MODAL_TABLES

F_TOL = {"none": 0.02, "paper-linear-skew": 0.01, "paper-linear-nonsym": 0.01}
"""Acceptance tolerances on relative frequency differences (issue 2)."""
ZETA_TOL_PP = 0.1


def modal_report(absorbers: str, n_modes: int, params: Path | None = None, compare: bool | None = None):
    """Modal analysis with the paper comparison, as (ModalResult, System, comparison rows, table name).

    The paper's table is compared when ``compare`` is true (default: only for the default parameters).
    """
    from .linear.modal import modal_analysis
    from .model.system import System
    from .reference import modal_table

    p = _params.load(params).with_absorbers(absorbers)
    system = System(p)
    result = modal_analysis(system.linearize(), n_modes)
    paper = modal_table(absorbers) if (params is None if compare is None else compare) else None
    rows = []
    for k in range(result.n_modes):
        row = {"index": k + 1, "f": float(result.f[k]), "zeta": float(result.zeta[k])}
        if paper is not None and k < len(paper["f"]):
            row.update({"f_paper": float(paper["f"][k]), "zeta_paper": float(paper["zeta"][k]),
                        "f_rel_diff": float(result.f[k] / paper["f"][k] - 1.0),
                        "zeta_diff_pp": float(100 * (result.zeta[k] - paper["zeta"][k]))})
        rows.append(row)
    return result, system, rows, (paper["table"] if paper else None)


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=5).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def modal_section(out: Path, params: Path | None = None) -> dict:
    """Run the three modal analyses, write their files into ``out`` and return the numbers."""
    lines = ["# rollerbattery: modal analysis beside the paper", "",
             f"package {version('rollerbattery')}, commit {_git_commit()}, python {platform.python_version()}", ""]
    if params is not None:
        lines += [f"parameters: {params} laid over the defaults", ""]
    summary: dict = {"modal": {}}
    for absorbers, n in (("none", 9), ("paper-linear-skew", 16), ("paper-linear-nonsym", 16)):
        t0 = time.perf_counter()
        result, system, rows, table = modal_report(absorbers, n, params, compare=True)
        result.to_netcdf(out / f"modal_{absorbers}.nc")
        if absorbers == "none":
            for m in (1, 2, 8):
                result.plot(modes=(m,), system=system, path=out / f"fig{4 + (m if m < 8 else 3)}_mode{m}.png")
        lines += [f"## {table}: absorbers {absorbers}", "",
                  "| mode | f paper | f ours | diff | zeta % paper | zeta % ours | diff pp | dominant |",
                  "|---|---|---|---|---|---|---|---|"]
        dom = result.dominant()
        for k, r in enumerate(rows):
            flag_f = " **!**" if abs(r["f_rel_diff"]) > F_TOL[absorbers] else ""
            flag_z = " **!**" if abs(r["zeta_diff_pp"]) > ZETA_TOL_PP else ""
            lines.append(f"| {k + 1} | {r['f_paper']:.3f} | {r['f']:.4f} | {100 * r['f_rel_diff']:+.2f} %{flag_f} | "
                         f"{100 * r['zeta_paper']:.2f} | {100 * r['zeta']:.2f} | {r['zeta_diff_pp']:+.2f}{flag_z} | {dom[k]} |")
        lines += ["", f"(**!**: beyond the tolerance, {100 * F_TOL[absorbers]:.0f} % in f, {ZETA_TOL_PP} pp in zeta;"
                  f" computed in {time.perf_counter() - t0:.2f} s)", ""]
        summary["modal"][absorbers] = {"table": MODAL_TABLES[absorbers], "modes": rows}
    lines += ["Figures: fig5_mode1.png, fig6_mode2.png, fig7_mode8.png (paper Figs. 5-7).", ""]
    (out / "summary.md").write_text("\n".join(lines))
    return summary
