"""The documentation is tested: every ```python block of README.md and docs/*.md runs (the blocks
of one page in order, in one namespace, in a scratch folder that sees `examples/` and
`tests/data/`), and whatever a statement prints must be what its ``# prints ...`` comment says
(numbers to the last digit shown); every relative link and anchor resolves; every page is in the
site's navigation; every `planecam ...` line of a bash block parses.

Conventions for writers (docs/index.md says the same):

- ```python blocks run; ```python no-run blocks do not (few, and each says why in its first
  line: ``# not run: ...``).
- ``print(x)  # prints 27 [ 2 11 23]``: the statement's output, whitespace collapsed, must match
  the text after ``# prints``; ``...`` stands for anything; each number written must equal the
  printed one to within one unit of its last digit (integers exactly).
- A statement that prints without a ``# prints`` comment fails the test: every printed number is
  checked.
"""

from __future__ import annotations

import ast
import contextlib
import io
import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
MAX_NO_RUN = 6  # blocks that do not run, over all pages
OPTIONAL = {"cv2", "dask", "distributed", "pandas", "pyarrow"}  # extras a page may need


@dataclass
class Block:
    page: Path
    line: int  # 1-based line of the block's first code line
    info: str  # the fence's info string: "python", "python no-run", "bash", ...
    code: str


def fenced_blocks(page: Path) -> list[Block]:
    blocks: list[Block] = []
    lines = page.read_text(encoding="utf-8").split("\n")
    i = 0
    while i < len(lines):
        m = re.match(r"^(\s*)```(.*)$", lines[i])
        if m:
            indent, info = len(m.group(1)), m.group(2).strip()
            start = i + 1
            j = start
            while j < len(lines) and not re.match(r"^\s*```\s*$", lines[j]):
                j += 1
            code = "\n".join(line[indent:] for line in lines[start:j])
            blocks.append(Block(page, start + 1, info, code + "\n"))
            i = j + 1
        else:
            i += 1
    return blocks


def python_blocks(page: Path) -> list[Block]:
    return [b for b in fenced_blocks(page) if b.info.split()[:1] == ["python"]]


def name(page: Path) -> str:
    return str(page.relative_to(ROOT))


# -- printed output --------------------------------------------------------------------------

NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
TOKEN = re.compile(rf"(\.\.\.)|({NUMBER})")


def expected_pattern(expected: str) -> tuple[re.Pattern[str], list[str]]:
    """A regex for the printed text, one group per number written, and the numbers."""
    parts: list[str] = []
    numbers: list[str] = []
    pos = 0
    for m in TOKEN.finditer(expected):
        parts.append(re.escape(expected[pos : m.start()]))
        if m.group(1):
            parts.append(".*?")
        else:
            parts.append(f"({NUMBER})")
            numbers.append(m.group(2))
        pos = m.end()
    parts.append(re.escape(expected[pos:]))
    return re.compile("".join(parts), re.S), numbers


def unit_of_last_digit(written: str) -> float:
    mantissa, _, exponent = written.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def same_number(written: str, printed: str) -> bool:
    if re.fullmatch(r"[-+]?\d+", written) and re.fullmatch(r"[-+]?\d+", printed):
        return int(written) == int(printed)
    w, p = float(written), float(printed)
    return abs(w - p) <= unit_of_last_digit(written) * (1 + 1e-9) + 1e-12 * abs(w)


def check_output(expected: str, printed: str) -> str | None:
    """None if `printed` matches `expected`, else why not."""
    expected = " ".join(expected.split())
    printed = " ".join(printed.split())
    pattern, written = expected_pattern(expected)
    m = pattern.fullmatch(printed)
    if m is None:
        return f"printed {printed!r}, the page says {expected!r}"
    for i, (w, p) in enumerate(zip(written, m.groups())):
        if not same_number(w, p):
            return f"number {i + 1}: printed {p}, the page says {w} (in {printed!r})"
    return None


def test_check_output_compares_numbers_to_their_last_digit():
    assert check_output("f = 962.8 ± 14.7 px", "f = 962.83 ± 14.66 px") is None
    assert check_output("f = 962.8 ± 14.7 px", "f = 963.0 ± 14.7 px") is not None
    assert check_output("f = 962.8 ± 14.7 px", "f = 962.8 ± 14.6 px") is None
    assert check_output("f = 962.8 ± 14.7 px", "f = 962.6 ± 14.7 px") is not None
    assert check_output("27 [ 2 11 23]", "27  [ 2 11 23]\n") is None
    assert check_output("27 [ 2 11 23]", "28 [ 2 11 23]") is not None
    assert (
        check_output("Solution(f=1101.07, ..., c=0.4)", "Solution(f=1101.07, a=1, c=0.4)") is None
    )
    assert check_output("1.5e-09", "1.6e-09") is None
    assert check_output("1.5e-09", "1.8e-09") is not None
    assert check_output("'OK'", "'NO'") is not None


# -- running the pages -----------------------------------------------------------------------


def prints_comment(block: Block, stmt: ast.stmt) -> str | None:
    lines = block.code.split("\n")[stmt.lineno - 1 : (stmt.end_lineno or stmt.lineno)]
    found = [m.group(1) for line in lines if (m := re.search(r"#\s*prints\b:?\s?(.*)$", line))]
    return " ".join(found) if found else None


def run_page(page: Path) -> int:
    """Runs the page's python blocks; returns the number of checked outputs."""
    namespace: dict[str, object] = {"__name__": "__main__"}
    checked = 0
    for block in python_blocks(page):
        if "no-run" in block.info.split():
            assert block.code.startswith("# not run:"), (
                f"{name(page)}:{block.line}: a no-run block says why on its first line "
                "('# not run: ...')"
            )
            continue
        tree = ast.parse(block.code, filename=name(page))
        for stmt in tree.body:
            expected = prints_comment(block, stmt)
            where = f"{name(page)}:{block.line + stmt.lineno - 1}"
            code = ast.Module(body=[stmt], type_ignores=[])
            ast.increment_lineno(code, block.line - 1)  # tracebacks point into the page
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                try:
                    exec(compile(code, name(page), "exec"), namespace)
                except ModuleNotFoundError as e:
                    if (e.name or "").split(".")[0] not in OPTIONAL:
                        raise
                    pytest.skip(f"{where} needs {e.name} (an optional extra; CI has it)")
            printed = out.getvalue()
            if expected is None:
                assert not printed, f"{where} prints {printed!r} without a '# prints' comment"
                continue
            problem = check_output(expected, printed)
            assert problem is None, f"{where}: {problem}"
            checked += 1
    return checked


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working folder where the pages' relative paths (examples/, tests/data/) resolve and
    whatever they write stays out of the repository."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=name)
def test_page_examples_run_and_print_what_they_say(page: Path, scratch: Path) -> None:
    run_page(page)


def test_the_pages_check_printed_numbers(scratch: Path) -> None:
    # The README's examples print numbers; a page whose checks vanished would pass silently.
    assert sum(1 for b in python_blocks(ROOT / "README.md") if "# prints" in b.code) >= 4


def test_few_blocks_do_not_run():
    no_run = [
        f"{name(b.page)}:{b.line}"
        for page in PAGES
        for b in python_blocks(page)
        if "no-run" in b.info.split()
    ]
    assert len(no_run) <= MAX_NO_RUN, no_run


def test_every_python_block_is_marked_python():
    # A ``` block of Python code without the python tag would escape the run above.
    for page in PAGES:
        for b in fenced_blocks(page):
            if b.info == "":
                looks_like_python = re.search(
                    r"^(import |from \w+ import |\w+ = pc\.)", b.code, re.M
                )
                assert not looks_like_python, f"{name(page)}:{b.line}: tag it ```python"


# -- links -----------------------------------------------------------------------------------

LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def prose(page: Path) -> str:
    """The page without its fenced blocks and inline code."""
    text = page.read_text(encoding="utf-8")
    text = re.sub(r"^\s*```.*?^\s*```\s*$", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def slug_mkdocs(heading: str) -> str:
    """Python-Markdown's toc slugify (mkdocs' default)."""
    value = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode("ascii")
    value = re.sub(r"[^\w\s-]", "", value).strip().lower()
    return re.sub(r"[-\s]+", "-", value)


def slug_github(heading: str) -> str:
    value = heading.strip().lower()
    value = re.sub(r"[^\w\- ]", "", value)
    return value.replace(" ", "-")


def headings(page: Path) -> list[str]:
    text = page.read_text(encoding="utf-8")
    text = re.sub(r"^\s*```.*?^\s*```\s*$", "", text, flags=re.S | re.M)
    found = []
    for line in text.split("\n"):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            found.append(re.sub(r"`([^`]*)`", r"\1", m.group(1)))
    return found


def anchors(page: Path, slug) -> set[str]:  # type: ignore[no-untyped-def]
    seen: dict[str, int] = {}
    out = set()
    for h in headings(page):
        s = slug(h)
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}_{n}" if slug is slug_mkdocs else f"{s}-{n}")
    return out


def links(page: Path) -> list[str]:
    return [m.group(1) for m in LINK.finditer(prose(page))]


def test_link_extraction():
    page = DOCS / "index.md"
    assert any(target.endswith(".md") for target in links(page))
    assert slug_mkdocs("Click on a photo: planecam ui") == "click-on-a-photo-planecam-ui"
    assert slug_github("The paper's experiment") == "the-papers-experiment"


@pytest.mark.parametrize("page", PAGES, ids=name)
def test_relative_links_and_anchors_resolve(page: Path) -> None:
    for target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
            continue
        path_part, _, anchor = target.partition("#")
        resolved = (page.parent / path_part).resolve() if path_part else page
        assert resolved.exists(), f"{name(page)}: link to {target}: no such file"
        if page.parent == DOCS:
            # The site is built from docs/ alone: a link out of it would be a dead link there.
            assert DOCS in resolved.parents or resolved == DOCS, (
                f"{name(page)}: link to {target} leaves docs/ (mention the file as `code`)"
            )
        if anchor:
            assert resolved.suffix == ".md", f"{name(page)}: anchor into a non-page {target}"
            for slug in (slug_mkdocs, slug_github):
                assert anchor in anchors(resolved, slug), (
                    f"{name(page)}: link to {target}: no heading with that anchor in "
                    f"{name(resolved)} ({slug.__name__})"
                )


def test_every_page_is_in_the_site_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8").split("\nnav:", 1)[1]
    listed = set(re.findall(r"^\s*-\s(?:[^:\n]*:\s)?([\w./-]+\.md)\s*$", nav, re.M))
    pages = {p.name for p in DOCS.glob("*.md")}
    assert pages - listed == set(), "add these pages to the nav of mkdocs.yml"
    assert listed - pages == set(), "the nav lists pages that do not exist"


def test_every_public_name_is_in_the_api_reference():
    """Every name of planecam.__all__ (constants aside: docs/api.md has their table) has its
    ::: entry on the reference page."""
    import planecam

    text = (DOCS / "api.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"^::: planecam\.(\w+)\s*$", text, re.M))
    names = {n for n in planecam.__all__ if not n.isupper() and not n.startswith("_")}
    assert names - documented == set(), "add a '::: planecam.NAME' line to docs/api.md"


def test_every_benchmark_table_is_on_the_measurements_page():
    # docs/measurements.md includes benchmarks/*.md as they are (scripts/mkdocs_hooks.py).
    text = (DOCS / "measurements.md").read_text(encoding="utf-8")
    included = set(re.findall(r'^--8<-- "([^"]+)"\s*$', text, re.M))
    for target in included:
        assert (ROOT / target).is_file(), target
    tables = {f"benchmarks/{p.name}" for p in (ROOT / "benchmarks").glob("*.md")}
    assert tables - included == set(), "include these in docs/measurements.md"


def command_lines() -> list[tuple[str, str]]:
    """(where, line) for each `planecam ...` line of the pages' bash blocks (usage lines with
    [OPTIONAL] placeholders aside)."""
    out = []
    for page in PAGES:
        for b in fenced_blocks(page):
            if b.info not in ("bash", "sh", "console"):
                continue
            for line in b.code.split("\n"):
                for part in line.split("&&"):
                    part = part.strip()
                    if part.startswith("planecam ") and "[" not in part:
                        out.append((name(page), part))
    return out


def test_every_command_line_shown_parses():
    import shlex

    from planecam.cli import build_parser

    lines = command_lines()
    assert len(lines) >= 5, lines
    for where, line in lines:
        try:
            build_parser().parse_args(shlex.split(line)[1:])
        except SystemExit as e:  # argparse's error, already on stderr
            raise AssertionError(f"{where}: {line!r} does not parse") from e
