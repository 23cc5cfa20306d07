"""The quick report opened in a real browser (headless Debian chromium, from disk, no network).

`.ci/run` installs chromium (Debian package) when /usr/bin/chromium is missing. Without it the test is
skipped on a developer machine and fails in CI (env ``CI`` set).
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--host-resolver-rules=MAP * ~NOTFOUND"]  # no name resolves: the page must need no network

CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.map.call(document.images, function (i) {
    return {src: i.getAttribute('src'), w: i.naturalWidth, h: i.naturalHeight, complete: i.complete};
  });
  var tables = Array.prototype.map.call(document.querySelectorAll('table'), function (t) {
    return {cls: t.className, rows: t.tBodies.length ? t.tBodies[0].rows.length : 0};
  });
  var pre = document.createElement('pre');
  pre.id = 'rb-check';
  pre.textContent = 'RBCHECK' + JSON.stringify({images: imgs, tables: tables}) + 'RBCHECK';
  document.body.appendChild(pre);
});
</script>"""


def _chromium_or_skip() -> Path:
    if CHROMIUM.exists():
        return CHROMIUM
    msg = f"{CHROMIUM} not found (Debian package chromium; .ci/run installs it)"
    if os.environ.get("CI"):
        pytest.fail(msg + ": required in CI")
    pytest.skip(msg)


def _run(args, tmp: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(CHROMIUM), *FLAGS, f"--user-data-dir={tmp}", *args], capture_output=True,
                          text=True, timeout=120)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    _chromium_or_skip()
    from rollerbattery.report import Budget, run_reproduction

    out = tmp_path_factory.mktemp("report")
    doc = run_reproduction(out, Budget("test", de_popsize=8, de_generations=3, frc_points=201, animation_frames=10, nl_generations=2,
                                          sweep_step=0.0175, mistuning_samples=3))
    return out, doc


def test_report_opens_in_chromium(report, tmp_path):
    out, doc = report
    page = (out / "index.html").read_text(encoding="utf-8")
    # self-contained: no script, no external resource
    assert "<script" not in page
    assert not re.search(r"""(src|href)\s*=\s*['"](https?:)?//""", page)
    # the check page is the report plus a script that writes what the browser loaded into the DOM
    check = out / "_browser_check.html"
    check.write_text(page.replace("</body>", CHECK_SCRIPT + "</body>"), encoding="utf-8")
    r = _run(["--virtual-time-budget=15000", "--dump-dom", check.as_uri()], tmp_path / "profile1")
    m = re.search(r'<pre id="rb-check">RBCHECK(.*?)RBCHECK</pre>', r.stdout, re.S)
    assert m, f"chromium did not run the check (rc {r.returncode}): {r.stderr[-2000:]}"
    res = json.loads(html.unescape(m.group(1)))

    figures = [f["path"] for st in doc["stages"].values() for f in st["figures"]]
    refs = {f["paper_ref"] for st in doc["stages"].values() for f in st["figures"]}
    assert {f"Fig. {i}" for i in (3, 4, 5, 6, 7, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21)} <= refs
    assert any(f.endswith(".gif") for f in figures)  # the transit animation
    assert sorted(i["src"] for i in res["images"]) == sorted(figures)
    broken = [i["src"] for i in res["images"] if not (i["w"] > 0 and i["h"] > 0)]
    assert not broken, f"images that did not load: {broken}"
    assert res["tables"], "no tables"
    empty = [t for t in res["tables"] if t["rows"] == 0]
    assert not empty, f"tables without rows: {empty}"
    n_cmp = sum(len(st["tables"]) for st in doc["stages"].values())
    assert sum(t["cls"] == "cmp" for t in res["tables"]) == n_cmp

    shot = out / "screenshot.png"
    r = _run(["--hide-scrollbars", "--window-size=1280,4000", f"--screenshot={shot}", (out / "index.html").as_uri()],
             tmp_path / "profile2")
    assert shot.exists(), f"no screenshot (rc {r.returncode}): {r.stderr[-2000:]}"
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    keep = os.environ.get("ROLLERBATTERY_SCREENSHOT")
    if keep:
        shutil.copyfile(shot, keep)
    print(f"screenshot: {shot}")
