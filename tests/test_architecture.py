"""The layering rules of issue 16, checked by ``scripts/check_imports.py``.

The repository tests hold the rules on today's tree (no import cycles, no upward imports, no
logic in ``lib.rs``, for the core, the bindings and the Python package); the unit tests check
the checker itself on small trees written to ``tmp_path``.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "scripts" / "check_imports.py"


def load_checker() -> ModuleType:
    spec = importlib.util.spec_from_file_location("check_imports", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["check_imports"] = module
    spec.loader.exec_module(module)
    return module


ci = load_checker()


def write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return root


def cycle_sets(layer: object) -> list[set[str]]:
    return [set(c["files"]) for c in layer.cycles]  # type: ignore[attr-defined]


def upward_pairs(layer: object) -> set[tuple[str, str, str | None]]:
    return {(e.source, e.target, e.item) for e in layer.upward}  # type: ignore[attr-defined]


# --------------------------------------------------------------------------------------------
# The repository


@pytest.fixture(scope="module")
def repo_layers() -> dict[str, object]:
    return {layer.name: layer for layer in ci.check(REPO)}


@pytest.mark.parametrize("name", ["core", "bindings", "python"])
def test_no_import_cycles(repo_layers: dict[str, object], name: str) -> None:
    layer = repo_layers[name]
    assert not layer.cycles, ci.report([layer])  # type: ignore[attr-defined]


@pytest.mark.parametrize("name", ["core", "bindings", "python"])
def test_no_upward_imports(repo_layers: dict[str, object], name: str) -> None:
    layer = repo_layers[name]
    assert not layer.upward, ci.report([layer])  # type: ignore[attr-defined]


@pytest.mark.parametrize("name", ["core", "bindings"])
def test_no_logic_in_lib_rs(repo_layers: dict[str, object], name: str) -> None:
    layer = repo_layers[name]
    assert not layer.lib_logic, ci.report([layer])  # type: ignore[attr-defined]


# --------------------------------------------------------------------------------------------
# The checker on Rust trees

LIB = """\
pub mod a;
pub mod b;
pub mod c;
"""


def test_rust_cycle_through_use_crate(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": LIB,
            "a.rs": "use crate::b::{Bee, self};\npub struct A;\n",
            "b.rs": "use crate::{c::{Cee}};\npub struct Bee;\n",
            "c.rs": "pub use crate::a::A;\npub struct Cee;\n",
        },
    )
    layer = ci.check_rust_crate(src)
    assert cycle_sets(layer) == [{"a.rs", "b.rs", "c.rs"}]
    path = layer.cycles[0]["paths"][0]
    assert {(e["from"], e["to"]) for e in path} == {
        ("a.rs", "b.rs"),
        ("b.rs", "c.rs"),
        ("c.rs", "a.rs"),
    }
    assert all(e["line"] == 1 for e in path)
    assert not layer.upward and not layer.lib_logic
    assert "a.rs:1" in ci.report([layer])


def test_rust_cycle_through_inline_path(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "pub mod refine;\npub mod estimate;\n",
            "refine/mod.rs": "mod system;\npub fn cost() -> f64 { system::x() }\n",
            "refine/system.rs": "pub fn x() -> f64 {\n    crate::estimate::start()\n}\n",
            "estimate.rs": "pub fn start() -> f64 {\n    1.0 + crate::refine::cost()\n}\n",
        },
    )
    layer = ci.check_rust_crate(src)
    assert cycle_sets(layer) == [{"refine/mod.rs", "refine/system.rs", "estimate.rs"}]
    lines = {(e["from"], e["line"]) for p in layer.cycles[0]["paths"] for e in p}
    assert ("refine/system.rs", 2) in lines and ("estimate.rs", 2) in lines


def test_rust_upward_use_super_of_item_defined_in_parent(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "pub mod refine;\n",
            "refine/mod.rs": "mod system;\npub struct Problem;\n",
            "refine/system.rs": "use super::Problem;\npub fn f(_: &Problem) {}\n",
        },
    )
    layer = ci.check_rust_crate(src)
    assert upward_pairs(layer) == {("refine/system.rs", "refine/mod.rs", "Problem")}
    assert not layer.cycles  # the parent does not use its child here


def test_rust_upward_to_lib_and_logic_in_lib(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": (
                "//! Docs.\n#![allow(dead_code)]\npub mod estimate;\n"
                "pub use estimate::Estimate;\n\n/// Options.\n#[derive(Debug)]\n"
                "pub struct SolveOptions;\n\npub(crate) fn check_inputs() {}\n"
                "pub const MAX: f64 = 1.0;\nimpl SolveOptions {}\n"
            ),
            "estimate.rs": "use crate::{check_inputs, SolveOptions};\npub struct Estimate;\n",
        },
    )
    layer = ci.check_rust_crate(src)
    assert upward_pairs(layer) == {
        ("estimate.rs", "lib.rs", "check_inputs"),
        ("estimate.rs", "lib.rs", "SolveOptions"),
    }
    logic = {(it["kind"], it["name"], it["line"]) for it in layer.lib_logic}
    assert logic == {
        ("struct", "SolveOptions", 8),
        ("fn", "check_inputs", 10),
        ("const", "MAX", 11),
        ("impl", "SolveOptions", 12),
    }


def test_rust_sibling_through_parent_path_is_not_upward(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "pub mod refine;\npub use refine::Lanes;\n",
            "refine/mod.rs": "mod dense;\npub mod system;\npub use system::Lanes;\n",
            "refine/system.rs": "pub struct Lanes;\n",
            # A sibling through the parent's path, and through the parent's re-exports.
            "refine/dense.rs": (
                "use crate::refine::system::Lanes;\nuse super::Lanes as L2;\n"
                "use crate::Lanes as L3;\nuse super::system;\n"
            ),
        },
    )
    layer = ci.check_rust_crate(src)
    assert not layer.upward, ci.report([layer])
    assert not layer.cycles and not layer.lib_logic
    targets = {e.target for e in layer.edges if e.source == "refine/dense.rs"}
    assert targets == {"refine/system.rs", "refine/mod.rs", "lib.rs"}


def test_rust_comments_and_strings_do_not_count(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "pub mod a;\npub mod b;\n",
            "a.rs": "pub fn f() {}\n",
            "b.rs": (
                "// use crate::a::f;\n/* crate::a::f() /* nested */ crate::a::f */\n"
                "/// see [`crate::a::f`]\npub fn g() -> &'static str {\n"
                '    let _c = \'"\';\n    let _s = "crate::a::f()";\n'
                '    let _r = r#"use crate::a::f; "quoted""#;\n    "x"\n}\n'
            ),
        },
    )
    layer = ci.check_rust_crate(src)
    assert not [e for e in layer.edges if e.source == "b.rs"], ci.report([layer])


def test_rust_tests_excluded(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "pub mod refine;\n",
            "refine/mod.rs": (
                "pub struct Problem;\n#[cfg(test)]\nmod tests;\n"
                "#[cfg(test)]\nmod inline {\n    use super::*;\n"
                "    use crate::refine::Problem;\n}\n"
            ),
            "refine/tests.rs": "use super::Problem;\nuse crate::refine::*;\n",
        },
    )
    layer = ci.check_rust_crate(src)
    assert layer.ok, ci.report([layer])
    assert layer.excluded == ["refine/tests.rs"]
    assert not layer.edges


def test_rust_super_super_and_other_crate(tmp_path: Path) -> None:
    src = write(
        tmp_path / "src",
        {
            "lib.rs": "mod a;\nmod estimate;\n",
            "a/mod.rs": "pub mod b;\nuse self::b::c::Cee;\n",
            "a/b/mod.rs": "pub mod c;\n",
            "a/b/c.rs": (
                "use super::super::super::estimate::x;\nuse planecam::estimate;\npub struct Cee;\n"
            ),
            "estimate.rs": "pub fn x() {}\n",
        },
    )
    layer = ci.check_rust_crate(src)
    edges = {(e.source, e.target) for e in layer.edges}
    assert ("a/b/c.rs", "estimate.rs") in edges and ("a/mod.rs", "a/b/c.rs") in edges
    # `planecam::estimate` names the other crate, not this crate's `estimate`.
    assert len([e for e in layer.edges if e.source == "a/b/c.rs"]) == 1


# --------------------------------------------------------------------------------------------
# The checker on Python trees


def test_python_cycle_through_lazy_import(tmp_path: Path) -> None:
    pkg = write(
        tmp_path / "planecam",
        {
            "__init__.py": "",
            "cli.py": "def main() -> None:\n    from .ui import run\n    run()\n",
            "ui/__init__.py": "from .api import run\n",
            "ui/api.py": "from ..cli import main\n\ndef run() -> None:\n    pass\n",
        },
    )
    layer = ci.check_python_package(pkg)
    assert cycle_sets(layer) == [{"cli.py", "ui/__init__.py", "ui/api.py"}]
    lines = {(e["from"], e["line"]) for p in layer.cycles[0]["paths"] for e in p}
    assert ("cli.py", 2) in lines
    assert not layer.upward


def test_python_upward_version_import(tmp_path: Path) -> None:
    pkg = write(
        tmp_path / "planecam",
        {
            "__init__.py": '__version__ = "1"\nfrom . import io\n',
            "cli.py": "from . import __version__\nfrom . import io\nimport planecam.io\n",
            "io.py": "",
            "ui/__init__.py": "",
            "ui/api.py": (
                "def f() -> str:\n    from .. import __version__\n    return __version__\n"
            ),
            "ui/server.py": "from . import api\nfrom planecam import ui\n",
            # The entry script of `python -m planecam.ui` runs its package: not upward.
            "ui/__main__.py": "from . import api\nimport planecam.ui\n",
        },
    )
    layer = ci.check_python_package(pkg)
    assert upward_pairs(layer) == {
        ("cli.py", "__init__.py", "__version__"),
        ("ui/api.py", "__init__.py", "__version__"),
        # `planecam.ui` is ui/__init__.py: the importer's own package.
        ("ui/server.py", "ui/__init__.py", None),
    }
    # The package root importing its children is downward and fine.
    assert ("__init__.py", "io.py") in {(e.source, e.target) for e in layer.edges}


def test_python_type_checking_import_not_counted(tmp_path: Path) -> None:
    pkg = write(
        tmp_path / "planecam",
        {
            "__init__.py": "",
            "a.py": (
                "from typing import TYPE_CHECKING\nimport typing\n"
                "if TYPE_CHECKING:\n    from .b import B\nelse:\n    B = None\n"
                "if typing.TYPE_CHECKING:\n    from . import b\n"
            ),
            "b.py": "from .a import B\n",
            "_core.pyi": "def f() -> None: ...\n",
            "c.py": "from ._core import f\nfrom . import _core\n",
        },
    )
    layer = ci.check_python_package(pkg)
    assert not layer.cycles, ci.report([layer])
    assert {(e.source, e.target) for e in layer.edges} == {("b.py", "a.py")}
    assert layer.ok


# --------------------------------------------------------------------------------------------
# The command line


def test_command_line_json_and_exit_status(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "crates/planecam/src/lib.rs": "pub mod a;\n",
            "crates/planecam/src/a.rs": "pub fn f() {}\n",
            "crates/planecam-python/src/lib.rs": "mod a;\n",
            "crates/planecam-python/src/a.rs": "use planecam::a::f;\n",
            "python/planecam/__init__.py": "",
            "python/planecam/cli.py": "from . import io\n",
            "python/planecam/io.py": "",
        },
    )
    cmd = [sys.executable, str(SCRIPT), "--root", str(tmp_path)]
    clean = subprocess.run(cmd + ["--json"], capture_output=True, text=True)
    assert clean.returncode == 0, clean.stdout + clean.stderr
    data = json.loads(clean.stdout)
    assert data["ok"] and [la["name"] for la in data["layers"]] == ["core", "bindings", "python"]

    (tmp_path / "python/planecam/io.py").write_text("from .cli import x\n", encoding="utf-8")
    dirty = subprocess.run(cmd, capture_output=True, text=True)
    assert dirty.returncode == 1
    assert "import cycle among 2 files: cli.py, io.py" in dirty.stdout
