"""The README's Python code blocks run as written (from the project root, as the README says)."""

import re
import shutil

import desim
from tests.conftest import ROOT

BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def test_the_readme_python_blocks_run_as_written(monkeypatch, capsys):
    blocks = BLOCK.findall((ROOT / "README.md").read_text())
    assert blocks, "README.md has no python code block"
    monkeypatch.chdir(ROOT)
    for code in blocks:
        names = {"__name__": "readme"}
        exec(compile(code, "README.md", "exec"), names)
        if isinstance(names.get("run"), desim.Run):  # the example's temporary folder
            shutil.rmtree(names["run"].path.parent)
    assert "bsm" in capsys.readouterr().out
