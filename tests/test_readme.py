"""The README's Python example runs and prints what the README says."""

from __future__ import annotations

import re
from pathlib import Path


def test_readme_python_examples_run(capsys):
    text = (Path(__file__).parent.parent / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 2
    namespace: dict[str, object] = {}
    for code in blocks:  # later blocks use the variables of earlier ones
        exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["e"].f > 0  # type: ignore[attr-defined]
    out = capsys.readouterr().out
    assert out.startswith("Solution(f=1101.07, alpha=0.9797")
    assert "[ True  True False] ['OK', 'OK', 'INVALID_INPUT']" in out
    assert "27 [ 2 11 23]" in out
    assert "f = 962.8 ± 14.7 px, flagged views [3]" in out
