"""mkdocs hooks of the documentation site (mkdocs.yml `hooks:`).

`--8<-- "benchmarks/NAME.md"` alone on a line of a page is replaced by that file (a path from the
repository root), its headings moved three levels down, so that a benchmark's table file, with
its own `# Title`, sits under the page's `## Section` without breaking the table of contents.
A missing file fails the build.

A fence ```` ```python no-run ```` (a block tests/test_docs.py does not run) is shown as
```` ```python ````: Python-Markdown's fences take the language alone."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^--8<-- "([^"]+)"\s*$', re.M)
NO_RUN = re.compile(r"^(\s*```python) no-run\s*$", re.M)


def demoted(text: str, levels: int = 3) -> str:
    out = []
    fence = False
    for line in text.split("\n"):
        if line.startswith("```"):
            fence = not fence
        if not fence and re.match(r"^#{1,6} ", line):
            hashes, rest = line.split(" ", 1)
            line = "#" * min(6, len(hashes) + levels) + " " + rest
        out.append(line)
    return "\n".join(out)


def include(match: re.Match[str]) -> str:
    path = ROOT / match.group(1)
    if not path.is_file():
        raise FileNotFoundError(f"--8<-- {match.group(1)}: no such file")
    return demoted(path.read_text(encoding="utf-8"))


def on_page_markdown(markdown: str, **kwargs: Any) -> str:
    return NO_RUN.sub(r"\1", INCLUDE.sub(include, markdown))
