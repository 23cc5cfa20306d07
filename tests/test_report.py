"""The reproduction framework (stages, rows and tolerances, results.json, HTML, model choices), on toy stages."""

from __future__ import annotations

import json
import sys
import types
from importlib import resources
from pathlib import Path

import pytest

from rollerbattery.report import (PAPER_ITEMS, STAGES, Budget, Figure, Row, Stage, StageResult, Table,
                                  run_reproduction)
from rollerbattery.report_html import markdown_to_html, model_choices

ROOT = Path(__file__).resolve().parents[1]


def test_rows_judge_their_tolerance():
    assert Row("f", 1.0, 1.015, 0.02).within is True
    assert Row("f", 1.0, 1.03, 0.02).within is False
    assert Row("f", 1.0, 0.97, 0.02).within is False
    assert Row("zeta", 1.03, 1.12, 0.1, "abs", unit="%").within is True
    assert Row("zeta", 1.03, 1.15, 0.1, "abs", unit="%").within is False
    assert Row("lambda", 2.0, 1.0, 0.0, "max_rel").within is True  # smaller is fine
    assert Row("lambda", 2.0, 2.1, 0.0, "max_rel").within is False
    assert Row("x", None, 1.0, 0.1).within is None and Row("x", 1.0, 2.0).within is None
    assert Row("x", 2.0, 3.0).rel_diff == pytest.approx(0.5)
    with pytest.raises(ValueError):
        Row("x", 1.0, 1.0, 0.1, "sideways")


def _toy_module():
    mod = types.ModuleType("rb_toy_stages")

    def good(ctx):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ctx.progress(1, 2)
        path = ctx.figure_path("toy.png")
        fig = plt.figure(figsize=(2, 2))
        plt.plot([0, 1], [0, 1])
        fig.savefig(path)
        plt.close(fig)
        rows = [Row("a", 1.0, 1.001, 0.01), Row("b", 1.0, 1.5, 0.01), Row("c", None, 3.0)]
        return StageResult(tables=[Table("Toy table", rows, paper_ref="Table 1")],
                           figures=[Figure(ctx.rel(path), "Paper Fig. 5: a toy", "Fig. 5")],
                           data={"answer": 42, "budget": ctx.budget.name})

    def uses_good(ctx):
        return StageResult(data={"twice": 2 * ctx.results["good"].data["answer"]})

    def broken(ctx):
        raise RuntimeError("toy failure")

    mod.good, mod.uses_good, mod.broken = good, uses_good, broken
    return mod


@pytest.fixture
def toy_run(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rb_toy_stages", _toy_module())
    stages = [Stage("good", "Good", ("Table 1", "Fig. 5"), run="rb_toy_stages:good"),
              Stage("uses_good", "Uses good", (), run="rb_toy_stages:uses_good", requires=("good",)),
              Stage("broken", "Broken", ("Table 2",), run="rb_toy_stages:broken"),
              Stage("after_broken", "After broken", (), run="rb_toy_stages:uses_good", requires=("broken",)),
              Stage("later", "Later", ("Table 6",), pending="issue 5")]
    doc = run_reproduction(tmp_path, Budget("toy", de_generations=1), stages=stages)
    return tmp_path, doc


def test_stage_statuses_and_results_json(toy_run):
    out, doc = toy_run
    st = doc["stages"]
    assert [st[n]["status"] for n in ("good", "uses_good", "broken", "after_broken", "later")] == \
        ["ok", "ok", "failed", "skipped", "pending"]
    assert st["uses_good"]["data"] == {"twice": 84}
    assert "toy failure" in st["broken"]["message"]
    assert st["later"]["tables"] == [] and st["later"]["message"] == "issue 5"
    rows = st["good"]["tables"][0]["rows"]
    assert [r["within"] for r in rows] == [True, False, None]
    assert set(rows[0]) >= {"quantity", "paper", "ours", "rel_diff", "tolerance"}
    assert st["good"]["tables"][0]["n_beyond_tolerance"] == 1
    assert json.loads((out / "results.json").read_text()) == doc  # plain JSON, round-trips
    prov = doc["provenance"]
    assert {"version", "git_commit", "cpu_count", "parameters_toml", "stage_wall_s", "seeds", "budget"} <= set(prov)
    assert "later" not in prov["stage_wall_s"] and prov["budget"]["name"] == "toy"
    assert doc["coverage"]["Table 1"] == [{"stage": "good", "status": "ok"}]
    assert doc["coverage"]["Table 6"] == [{"stage": "later", "status": "pending"}]
    assert set(PAPER_ITEMS) <= set(doc["coverage"])
    assert (out / "summary.md").read_text().count("**!**") >= 1


def test_html_highlights_and_is_self_contained(toy_run):
    out, _ = toy_run
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count("<tr class='beyond'>") == 1 and page.count("<tr class='within'>") == 1
    assert "<img src='figures/toy.png'" in page and (out / "figures" / "toy.png").exists()
    assert "Paper Fig. 5: a toy" in page
    assert "toy failure" in page and "issue 5" in page
    assert "<style>" in page and "<script" not in page and "http://" not in page and "https://" not in page
    assert "Model choices" in page and "Provenance" in page and "Parameters (TOML)" in page


def test_stage_list_covers_the_paper():
    covered = {item for s in STAGES for item in s.covers}
    assert set(PAPER_ITEMS) <= covered, f"paper items with no stage: {set(PAPER_ITEMS) - covered}"
    names = [s.name for s in STAGES]
    assert len(set(names)) == len(names)
    for s in STAGES:
        assert (s.run is None) == bool(s.pending), s.name
        assert all(q in names[:names.index(s.name)] for q in s.requires), f"{s.name} requires a later stage"
        if s.run is not None:
            assert callable(s.function())


def test_model_md_shipped_copy_is_identical():
    canonical = ROOT / "docs" / "model.md"
    shipped = resources.files("rollerbattery.data").joinpath("model.md").read_text(encoding="utf-8")
    assert shipped == canonical.read_text(encoding="utf-8"), \
        "src/rollerbattery/data/model.md differs from docs/model.md: cp docs/model.md src/rollerbattery/data/model.md"
    text, source = model_choices()
    assert source == "docs/model.md" and text == shipped


def test_markdown_converter():
    md = ("# Title\n\nSome *em* and **strong** `a|b` [link](x.html).\n\n- one\n  - nested\n- two\n\n"
          "| a | b |\n|---|---|\n| 1 \\| 2 | `c` |\n\n1. first\n2. second\n\n```\n<code>\n```\n")
    h = markdown_to_html(md, heading_offset=1)
    assert "<h2>Title</h2>" in h
    assert "<em>em</em>" in h and "<strong>strong</strong>" in h and "<code>a|b</code>" in h
    assert '<a href="x.html">link</a>' in h
    assert h.count("<ul>") == 2 and "<li>nested</li>" in h and "<ol>" in h
    assert "<td>1 | 2</td>" in h and "<td><code>c</code></td>" in h
    assert "&lt;code&gt;" in h


def test_design_stage_in_blocks_equals_one_uninterrupted_run(tmp_path):
    """The stage runs DE in resumed blocks (for its progress bar); the design is that of one run."""
    import numpy as np

    from rollerbattery.design.evolution import evolve
    from rollerbattery.design.linear import battery_bounds
    from rollerbattery.design.objectives import LinearAbsorberProblem
    from rollerbattery.parameters import Parameters

    budget = Budget("tiny", de_popsize=6, de_generations=5, frc_points=101, seed=3)
    stages = [s for s in STAGES if s.name == "design_linear"]
    doc = run_reproduction(tmp_path, budget, stages=stages)
    st = doc["stages"]["design_linear"]
    assert st["status"] == "ok", st["message"]
    prob = LinearAbsorberProblem(Parameters(), "skew", freqs=np.linspace(0.02, 0.40, 101))
    r = evolve(prob.evaluate_batch, battery_bounds(), popsize=6, generations=5, seed=3)
    data = st["data"]["skew"]
    assert data["objective"] == r.fun and data["history"] == [float(v) for v in r.history]
    assert data["generations"] == 5 and data["objective_paper"] > 0
    assert (tmp_path / data["design_file"]).exists()
    assert {t["paper_ref"] for t in st["tables"]} == {"Table 3"}
    assert any(f["paper_ref"] == "Fig. 14" for f in st["figures"])


def test_cli_reproduce_refuses_bad_options(tmp_path):
    from typer.testing import CliRunner

    from rollerbattery.cli import app

    runner = CliRunner()
    r = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--budget", "huge"])
    assert r.exit_code == 2 and "quick" in r.output
    r = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--workers", "2", "--scheduler", "tcp://x:1"])
    assert r.exit_code == 2 and "exclusive" in r.output
    assert not (tmp_path / "index.html").exists()


def test_model_choices_fall_back_to_the_shipped_copy(monkeypatch, tmp_path):
    import rollerbattery.report_html as rh

    monkeypatch.setattr(rh, "MODEL_MD_REPO", tmp_path / "absent.md")
    text, source = rh.model_choices()
    assert "package" in source and text.startswith("# The roller-battery model")
