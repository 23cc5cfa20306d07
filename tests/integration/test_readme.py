"""The README's Python API block runs as written, using only the names the package exports."""

import re

from conftest import ROOT


def test_readme_api_script_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    block = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert block.startswith("import rollerbattery as rb")
    # only the public names of the package are used
    used = set(re.findall(r"\brb\.([A-Za-z_]+)", block))
    import rollerbattery

    assert used <= set(rollerbattery.__all__), used - set(rollerbattery.__all__)
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)  # noqa: S102 - the documented script itself
    assert scope["r"].ok and scope["res"].status[0] == 0
    assert scope["lin"].objective <= scope["lin"].objective_uncontrolled
