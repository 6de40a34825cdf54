"""The README is the front page: the two set-up commands as they are run, an example for each main
job (their code runs and their output is checked in tests/test_docs.py), the headline table beside
the peers, and a length a newcomer reads."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def blocks(tag: str) -> list[str]:
    return re.findall(rf"^```{tag}\n(.*?)^```", README, re.S | re.M)


def test_the_two_set_up_commands_are_there_as_run():
    bash = blocks("bash")
    assert "pip install . && planecam solve examples/left13.json\n" in bash
    assert "./scripts/test.sh\n" in bash
    assert (ROOT / "examples" / "left13.json").exists()
    assert (ROOT / "scripts" / "test.sh").stat().st_mode & 0o111


def test_an_example_per_main_job():
    code = "\n".join(blocks("python"))
    for call in (
        "pc.solve_p4p(",
        "pc.estimate(",
        "pc.calibrate(",
        "pc.estimate_robust(",
        "frame.estimate_kwargs()",
        "pc.solve_p4p_batch(",
    ):
        assert call in code, call
    commands = "\n".join(blocks("bash"))
    for command in ("planecam calibrate", "planecam pitch", "planecam ui"):
        assert command in commands, command


def test_the_examples_print_the_numbers_the_old_readme_promised():
    code = "\n".join(blocks("python"))
    assert "# prints Solution(f=1101.07, alpha=0.9797" in code
    assert "# prints [ True True False] ['OK', 'OK', 'INVALID_INPUT']" in code
    assert "# prints 27 [ 2 11 23]" in code
    assert "# prints f = 962.8 ± 14.7 px, flagged views [3]" in code


def test_the_headline_table_links_the_full_tables():
    table = README.split("## How it measures up", 1)[1].split("\n## ", 1)[0]
    linked = set(re.findall(r"\]\((benchmarks/[\w.]+\.md)\)", table))
    assert len(linked) >= 5, linked
    for path in linked:
        assert (ROOT / path).exists(), path


def test_a_front_page_not_a_manual():
    assert 150 <= len(README.splitlines()) <= 250
