"""Markdown of the report: ``summary.md``, the "Model choices" source and a tiny markdown-to-HTML converter.

:func:`summary_markdown` writes the stages' tables as markdown (``summary.md``). :func:`model_choices`
reads ``docs/model.md`` (found relative to this file in a source checkout, else the copy shipped as
package data), which :func:`markdown_to_html` converts for the report's "Model choices" section.

The converter handles what ``docs/model.md`` uses: ATX headings, paragraphs, nested bullet and
numbered lists, pipe tables (with ``\\|`` escapes), fenced code, inline code, bold, italics and links.
It is dependency-free on purpose (one file, one page to convert).
"""

from __future__ import annotations

import html
import re
from importlib import resources
from pathlib import Path
from typing import Any, Sequence

from .tables import StageResult, fmt, fmt_diff, fmt_tol

MODEL_MD_REPO = Path(__file__).resolve().parents[3] / "docs" / "model.md"
"""``docs/model.md`` of a source checkout (used when present)."""


_CODE = "\x00C{}\x00"


def inline_markdown(text: str) -> str:
    """Convert inline markdown (code, bold, italics, links) of one line to HTML, escaping the rest.

    Parameters
    ----------
    text : str
        Markdown text without block structure.

    Returns
    -------
    str
        HTML.
    """
    codes: list[str] = []

    def keep(m: re.Match) -> str:
        codes.append(f"<code>{html.escape(m.group(1))}</code>")
        return _CODE.format(len(codes) - 1)

    text = re.sub(r"`([^`]+)`", keep, text)
    text = text.replace("\\|", "|").replace("\\*", "\x01").replace("\\_", "\x02")
    text = html.escape(text, quote=False)
    text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
    text = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?!\w)", r"<em>\1</em>", text)
    text = re.sub(r"(?<!\w)_(?!\s)(.+?)(?<!\s)_(?!\w)", r"<em>\1</em>", text)
    text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", lambda m: f'<a href="{html.escape(m.group(2))}">{m.group(1)}</a>', text)
    text = text.replace("\x01", "*").replace("\x02", "_")
    return re.sub("\x00C(\\d+)\x00", lambda m: codes[int(m.group(1))], text)


def _split_row(line: str) -> list[str]:
    s = line.strip()
    if s.startswith("|"):
        s = s[1:]
    if s.endswith("|") and not s.endswith("\\|"):
        s = s[:-1]
    return [c.strip() for c in re.split(r"(?<!\\)\|", s)]


_LIST = re.compile(r"^(\s*)([-*+]|\d+[.)])\s+(.*)$")


def markdown_to_html(text: str, heading_offset: int = 0) -> str:
    """Convert a markdown document to an HTML fragment.

    Parameters
    ----------
    text : str
        Markdown (see the module docstring for the supported subset).
    heading_offset : int
        Added to every heading level (e.g. 1 turns ``#`` into ``<h2>``), capped at 6.

    Returns
    -------
    str
        HTML fragment.
    """
    lines = text.replace("\r\n", "\n").split("\n")
    out: list[str] = []
    i = 0
    para: list[str] = []

    def flush_para() -> None:
        if para:
            out.append("<p>" + inline_markdown(" ".join(s.strip() for s in para)) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        if line.strip().startswith("```"):
            flush_para()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1:j])) + "</code></pre>")
            i = j + 1
            continue
        m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
        if m:
            flush_para()
            lvl = min(6, len(m.group(1)) + heading_offset)
            out.append(f"<h{lvl}>{inline_markdown(m.group(2))}</h{lvl}>")
            i += 1
            continue
        if (line.lstrip().startswith("|") and i + 1 < len(lines)
                and re.match(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$", lines[i + 1])):
            flush_para()
            head = _split_row(line)
            j = i + 2
            body = []
            while j < len(lines) and lines[j].strip().startswith("|"):
                body.append(_split_row(lines[j]))
                j += 1
            t = ["<table class='md'><thead><tr>" + "".join(f"<th>{inline_markdown(c)}</th>" for c in head)
                 + "</tr></thead><tbody>"]
            for r in body:
                t.append("<tr>" + "".join(f"<td>{inline_markdown(c)}</td>" for c in r) + "</tr>")
            out.append("".join(t) + "</tbody></table>")
            i = j
            continue
        if _LIST.match(line):
            flush_para()
            i = _list_block(lines, i, out)
            continue
        if not line.strip():
            flush_para()
        else:
            para.append(line)
        i += 1
    flush_para()
    return "\n".join(out)


def _list_block(lines: list[str], i: int, out: list[str]) -> int:
    """Convert the (possibly nested) list starting at line ``i``; return the next line index."""
    stack: list[tuple[int, str]] = []  # (indent, tag)
    items_open: list[bool] = []
    buf: list[str] = []
    while i < len(lines):
        line = lines[i]
        m = _LIST.match(line)
        if m:
            indent = len(m.group(1).expandtabs(4))
            tag = "ol" if m.group(2)[0].isdigit() else "ul"
            while stack and indent < stack[-1][0]:
                buf.append("</li>" if items_open.pop() else "")
                buf.append(f"</{stack.pop()[1]}>")
            if not stack or indent > stack[-1][0]:
                buf.append(f"<{tag}>")
                stack.append((indent, tag))
                items_open.append(False)
            if items_open[-1]:
                buf.append("</li>")
            buf.append("<li>" + inline_markdown(m.group(3)))
            items_open[-1] = True
            i += 1
        elif line.strip() and line.startswith(" ") and stack:  # continuation of the current item
            buf.append(" " + inline_markdown(line.strip()))
            i += 1
        else:
            break
    while stack:
        buf.append("</li>" if items_open.pop() else "")
        buf.append(f"</{stack.pop()[1]}>")
    out.append("".join(buf))
    return i


def model_choices() -> tuple[str, str]:
    """The markdown of "Model choices" and where it came from.

    Returns
    -------
    tuple of str
        ``(markdown, source)``: ``docs/model.md`` of the source checkout when it exists, otherwise
        the copy shipped as package data (``rollerbattery/data/model.md``).
    """
    if MODEL_MD_REPO.is_file():
        return MODEL_MD_REPO.read_text(encoding="utf-8"), "docs/model.md"
    text = resources.files("rollerbattery.data").joinpath("model.md").read_text(encoding="utf-8")
    return text, "the copy of docs/model.md shipped in the package (rollerbattery/data/model.md)"


# -- summary.md ------------------------------------------------------------------------------------
def summary_markdown(results: Sequence[StageResult], prov: dict[str, Any]) -> str:
    """The stages' tables as markdown (``summary.md``).

    Parameters
    ----------
    results : sequence of StageResult
        The stages' results.
    prov : dict
        Provenance (:func:`rollerbattery.report.runner.provenance`).

    Returns
    -------
    str
    """
    lines = ["# rollerbattery: the paper's results beside ours", "",
             f"package {prov['version']}, commit {prov['git_commit']}, {prov['budget_text']}; "
             f"total {prov['wall_s']:.1f} s. The full report is index.html.", ""]
    for r in results:
        lines += [f"## {r.title} ({r.name}: {r.status}{'' if r.status == 'pending' else f', {r.wall_s:.1f} s'})", ""]
        if r.status != "ok":
            lines += [r.message.strip().splitlines()[-1] if r.message.strip() else "", ""]
            continue
        lines += [*r.notes, ""] if r.notes else []
        for t in r.tables:
            cols = ["quantity", "paper", "ours", "difference", "tolerance", *t.extra_columns]
            lines += [f"### {t.title}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
            for row in t.rows:
                flag = " **!**" if row.within is False else ""
                cells = [row.quantity, fmt(row.paper), fmt(row.ours), fmt_diff(row) + flag, fmt_tol(row),
                         *(str(row.extra.get(c, "")) for c in t.extra_columns)]
                lines.append("| " + " | ".join(cells) + " |")
            lines += ["", t.note, ""] if t.note else [""]
        for f in r.figures:
            lines.append(f"- {f.path}: {f.caption}")
        lines.append("")
    lines += ["(**!**: beyond the row's tolerance; the table's note states the tolerance and why)", ""]
    return "\n".join(lines)


__all__ = ["MODEL_MD_REPO", "inline_markdown", "markdown_to_html", "model_choices", "summary_markdown"]
