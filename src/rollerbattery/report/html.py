"""The self-contained HTML report (``index.html``).

The page has inline CSS and no script; it refers only to the PNG figures next to it (relative
paths), so it opens from disk with no server and no network. Its sections: a summary of the stages,
the coverage of the paper's tables and figures, one section per stage (tables with the paper's value,
ours, the difference and the tolerance; rows beyond the tolerance highlighted; figures with captions
naming the paper figure), "Model choices" (``docs/model.md`` converted at run time, or the copy shipped
in the package data; :mod:`rollerbattery.report.markdown`) and the provenance.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any, Sequence

from .markdown import markdown_to_html, model_choices
from .tables import StageResult, fmt, fmt_diff, fmt_tol


# -- the page ----------------------------------------------------------------------------------------
CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:0 auto;
 max-width:1150px;padding:0 1.2em 3em;color:#1d1d1f;line-height:1.45}
h1{margin-top:1em;font-size:1.7em} h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.4em} code{background:#f2f2f4;padding:0 .25em;border-radius:3px;font-size:.92em}
table{border-collapse:collapse;margin:.6em 0 1em;font-size:.9em}
th,td{border:1px solid #d6d6db;padding:.2em .55em;text-align:right;vertical-align:top}
th{background:#f0f0f4} td.q,th.q{text-align:left} table.md td,table.md th{text-align:left}
tr.beyond td{background:#fde2e1} tr.beyond td.d{color:#b00020;font-weight:bold}
tr.within td.d{color:#0a6b2e} .legend span{padding:0 .4em;margin-right:.6em}
.ok{color:#0a6b2e;font-weight:bold}.failed{color:#b00020;font-weight:bold}
.pending,.skipped{color:#8a5a00;font-weight:bold}
figure{margin:1em 0;display:inline-block;max-width:100%;vertical-align:top}
figure img{max-width:100%;border:1px solid #e3e3e8}
figcaption{font-size:.88em;color:#444;max-width:60em}
pre{background:#f6f6f8;padding:.7em;overflow-x:auto;font-size:.85em}
.note{font-size:.9em;color:#444} .stage{margin-bottom:2em}
nav a{margin-right:.9em}
"""


def _e(s: Any) -> str:
    return html.escape(str(s))


def _table_html(t, tid: str) -> str:
    cols = ["quantity", "paper", "ours", "difference", "tolerance", *t.extra_columns]
    h = [f"<h3 id='{tid}'>{_e(t.title)}</h3>", f"<table class='cmp' data-paper-ref='{_e(t.paper_ref or '')}'>",
         "<thead><tr>" + "".join(f"<th class='q'>{_e(c)}</th>" if c == "quantity" else f"<th>{_e(c)}</th>"
                                 for c in cols) + "</tr></thead><tbody>"]
    for r in t.rows:
        cls = {True: "within", False: "beyond", None: ""}[r.within]
        unit = f" {r.unit}" if r.unit and r.tol_kind != "abs" and r.unit != "%" else ""
        cells = [f"<td class='q'>{_e(r.quantity)}</td>", f"<td>{_e(fmt(r.paper))}{_e(unit)}</td>",
                 f"<td>{_e(fmt(r.ours))}{_e(unit)}</td>", f"<td class='d'>{_e(fmt_diff(r))}</td>",
                 f"<td>{_e(fmt_tol(r))}</td>", *(f"<td>{_e(r.extra.get(c, ''))}</td>" for c in t.extra_columns)]
        h.append(f"<tr class='{cls}'>" + "".join(cells) + "</tr>")
    h.append("</tbody></table>")
    if t.n_beyond:
        h.append(f"<p class='note'><strong>{t.n_beyond} row(s) beyond the tolerance</strong> (highlighted).</p>")
    if t.note:
        h.append(f"<p class='note'>{_e(t.note)}</p>")
    return "\n".join(h)


def _stage_html(r: StageResult) -> str:
    h = [f"<section class='stage' id='stage-{_e(r.name)}'>",
         f"<h2>{_e(r.title)}</h2>",
         f"<p>Stage <code>{_e(r.name)}</code>: <span class='{_e(r.status)}'>{_e(r.status)}</span>"
         + (f", {r.wall_s:.1f} s" if r.status != "pending" else "")
         + (f". Paper: {_e(', '.join(r.covers))}." if r.covers else ".") + "</p>"]
    if r.status == "pending":
        h.append(f"<p class='note'>Not reproduced yet: waits for {_e(r.message)}. No numbers are shown.</p>")
    elif r.status == "skipped":
        h.append(f"<p class='note'>Skipped: {_e(r.message)}.</p>")
    elif r.status == "failed":
        h.append(f"<p class='failed'>This stage failed:</p><pre>{_e(r.message)}</pre>")
    for n in r.notes:
        h.append(f"<p class='note'>{_e(n)}</p>")
    for k, t in enumerate(r.tables):
        h.append(_table_html(t, f"{r.name}-t{k + 1}"))
    for f in r.figures:
        h.append(f"<figure><img src='{_e(f.path)}' alt='{_e(f.paper_ref or f.path)}'>"
                 f"<figcaption>{_e(f.caption)}</figcaption></figure>")
    files = [*r.netcdf, *r.files]
    if files:
        h.append("<p class='note'>Data: " + ", ".join(f"<a href='{_e(p)}'><code>{_e(p)}</code></a>" for p in files)
                 + "</p>")
    h.append("</section>")
    return "\n".join(h)


def _coverage_html(coverage: dict[str, list[dict[str, str]]]) -> str:
    h = ["<table class='cov'><thead><tr><th class='q'>paper item</th><th class='q'>stage(s)</th>"
         "<th class='q'>status</th></tr></thead><tbody>"]
    for item, entries in coverage.items():
        stages = ", ".join(f"<a href='#stage-{_e(e['stage'])}'>{_e(e['stage'])}</a>" for e in entries) or "\u2014"
        status = ", ".join(f"<span class='{_e(e['status'])}'>{_e(e['status'])}</span>" for e in entries) or "none"
        h.append(f"<tr><td class='q'>{_e(item)}</td><td class='q'>{stages}</td><td class='q'>{status}</td></tr>")
    h.append("</tbody></table>")
    return "\n".join(h)


def _provenance_html(prov: dict[str, Any], results: Sequence[StageResult]) -> str:
    keys = [("package version", prov["version"]),
            ("git commit", prov["git_commit"] + (" (with uncommitted changes)" if prov.get("git_dirty") else "")),
            ("python / numpy / scipy", f"{prov['python']} / {prov['numpy']} / {prov['scipy']}"),
            ("machine", f"{prov['platform']}, {prov['cpu_count']} CPUs"),
            ("date (UTC)", prov["date_utc"]), ("command", prov.get("command", "")),
            ("budget", prov["budget_text"]),
            ("seeds", ", ".join(f"{k}: {v}" for k, v in prov["seeds"].items())),
            ("design workers", prov["workers"]),
            ("parameters", prov["params_file"] or "defaults"), ("total wall time", f"{prov['wall_s']:.1f} s")]
    h = ["<table class='prov'><tbody>"]
    h += [f"<tr><th class='q'>{_e(k)}</th><td class='q'>{_e(v)}</td></tr>" for k, v in keys]
    h.append("</tbody></table>")
    h.append("<h3>Wall time of each stage</h3><table class='walls'><thead><tr><th class='q'>stage</th>"
             "<th class='q'>status</th><th>wall time, s</th></tr></thead><tbody>")
    for r in results:
        h.append(f"<tr><td class='q'>{_e(r.name)}</td><td class='q'>{_e(r.status)}</td>"
                 f"<td>{'' if r.status == 'pending' else f'{r.wall_s:.2f}'}</td></tr>")
    h.append("</tbody></table>")
    h.append(f"<h3>Parameters (TOML)</h3><pre>{_e(prov['parameters_toml'])}</pre>")
    return "\n".join(h)


def render_html(results: Sequence[StageResult], prov: dict[str, Any], coverage: dict[str, list[dict[str, str]]],
                model_md: tuple[str, str] | None = None) -> str:
    """The report page as a string.

    Parameters
    ----------
    results : sequence of StageResult
        The stages' results, in order.
    prov : dict
        Provenance (:func:`rollerbattery.report.runner.provenance`).
    coverage : dict
        Coverage of the paper (:func:`rollerbattery.report.runner.coverage`).
    model_md : (str, str), optional
        Markdown of the model choices and its source (default :func:`model_choices`).

    Returns
    -------
    str
        A complete HTML document.
    """
    md, src = model_choices() if model_md is None else model_md
    n_ok = sum(r.status == "ok" for r in results)
    n_beyond = sum(t.n_beyond for r in results for t in r.tables)
    summary = ["<table class='stages'><thead><tr><th class='q'>stage</th><th class='q'>paper items</th>"
               "<th class='q'>status</th><th>rows beyond tolerance</th><th>wall time, s</th></tr></thead><tbody>"]
    for r in results:
        nb = sum(t.n_beyond for t in r.tables)
        summary.append(f"<tr><td class='q'><a href='#stage-{_e(r.name)}'>{_e(r.name)}</a></td>"
                       f"<td class='q'>{_e(', '.join(r.covers))}</td><td class='q'><span class='{_e(r.status)}'>"
                       f"{_e(r.status)}</span></td><td>{nb if r.status == 'ok' else ''}</td>"
                       f"<td>{'' if r.status == 'pending' else f'{r.wall_s:.1f}'}</td></tr>")
    summary.append("</tbody></table>")
    body = [
        "<h1>rollerbattery: the paper's results recomputed</h1>",
        "<p>Reference: <em>Nonlinear vibration absorbers for ropeway roller batteries control</em>. Every table "
        "shows the paper's value, ours, the difference (relative, or in percentage points for damping ratios) and "
        "the tolerance where the comparison has an acceptance criterion (the table's note states it and why); "
        "<span style='background:#fde2e1'>highlighted rows</span> are beyond it, a dash means no tolerance or no "
        "paper value. All quantities are nondimensional "
        "(frequencies in cycles per unit time).</p>",
        f"<p>{_e(prov['budget_text'])}. {n_ok} of {len(results)} stages ran; {n_beyond} row(s) beyond tolerance; "
        f"total {prov['wall_s']:.1f} s; commit {_e(prov['git_commit'])}.</p>",
        "<nav><a href='#stages'>Stages</a><a href='#coverage'>Coverage</a>"
        + "".join(f"<a href='#stage-{_e(r.name)}'>{_e(r.name)}</a>" for r in results if r.status != "pending")
        + "<a href='#model-choices'>Model choices</a><a href='#provenance'>Provenance</a></nav>",
        "<h2 id='stages'>Stages</h2>", "\n".join(summary),
        "<h2 id='coverage'>Coverage of the paper</h2>",
        "<p class='note'>Every result table and figure of the paper, the stage that reproduces it and its "
        "status. Pending stages wait for physics that is not implemented yet.</p>", _coverage_html(coverage),
        *(_stage_html(r) for r in results),
        "<section id='model-choices'><h2>Model choices</h2>",
        f"<p class='note'>Generated at run time from {_e(src)}.</p>",
        markdown_to_html(md, heading_offset=2), "</section>",
        "<section id='provenance'><h2>Provenance</h2>", _provenance_html(prov, results), "</section>",
    ]
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            "<title>rollerbattery: reproduction report</title>"
            f"<style>{CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_html(path: str | Path, results: Sequence[StageResult], prov: dict[str, Any],
               coverage: dict[str, list[dict[str, str]]]) -> Path:
    """Write :func:`render_html` to ``path``.

    Parameters
    ----------
    path : str or Path
        The HTML file (its directory holds the figures).
    results : sequence of StageResult
        The stages' results, in order.
    prov : dict
        Provenance.
    coverage : dict
        Coverage of the paper.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.write_text(render_html(results, prov, coverage), encoding="utf-8")
    return path


__all__ = ["CSS", "render_html", "write_html"]
