"""Docstrings are the API reference (docs/api.md, docs/api-modules.md): every public name has one,
the compiled module's are in its stub and say what the binary says, every option of a compiled
function is documented, and a default a docstring states is the signature's default."""

from __future__ import annotations

import ast
import importlib
import inspect
import re
from pathlib import Path
from types import ModuleType
from typing import Any

import planecam
import pytest
from planecam import _planecam

STUB = Path(planecam.__file__).parent / "_planecam.pyi"
PUBLIC_MODULES = [
    "planecam",
    "planecam.broadcast",
    "planecam.crossval",
    "planecam.detect",
    "planecam.io",
    "planecam.experiment",
    "planecam.pitch",
    "planecam.dask",
]


def module(name: str) -> ModuleType:
    if name == "planecam.dask":
        pytest.importorskip("pandas")
    return importlib.import_module(name)


def public_names(mod: ModuleType) -> list[str]:
    """`__all__`, or the functions and classes the module defines itself."""
    names = getattr(mod, "__all__", None)
    if names is not None:
        return list(names)
    return [
        n
        for n, o in vars(mod).items()
        if not n.startswith("_")
        and (inspect.isfunction(o) or inspect.isclass(o))
        and getattr(o, "__module__", "").startswith(mod.__name__)
    ]


# -- the stub --------------------------------------------------------------------------------


def stub() -> dict[str, Any]:
    """name -> docstring for the stub's functions; class name -> {"": doc, prop: doc}."""
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    out: dict[str, Any] = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out[node.name] = ast.get_docstring(node)
        elif isinstance(node, ast.ClassDef):
            members = {"": ast.get_docstring(node)}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members[item.name] = ast.get_docstring(item)
            out[node.name] = members
    return out


STUB_DOCS = stub()


def doc_of(owner: ModuleType, name: str, obj: object) -> str | None:
    if getattr(obj, "__module__", None) == "planecam._planecam" or owner is _planecam:
        entry = STUB_DOCS.get(name)
        return entry[""] if isinstance(entry, dict) else entry
    doc = inspect.getdoc(obj)
    if inspect.isclass(obj) and doc and doc.startswith(obj.__name__ + "("):
        return None  # the signature a dataclass writes when it has no docstring
    return doc


@pytest.mark.parametrize("name", PUBLIC_MODULES)
def test_every_public_name_has_a_docstring(name: str) -> None:
    mod = module(name)
    assert inspect.getdoc(mod), f"{name} has no module docstring"
    missing = []
    for n in public_names(mod):
        obj = getattr(mod, n)
        if not (inspect.isclass(obj) or callable(obj)):
            continue  # constants: the table of docs/api.md
        if not doc_of(mod, n, obj):
            missing.append(n)
            continue
        if inspect.isclass(obj) and getattr(obj, "__module__", "") != "planecam._planecam":
            for attr, value in vars(obj).items():
                if attr.startswith("_"):
                    continue
                f = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                if (inspect.isfunction(f) or isinstance(value, property)) and not inspect.getdoc(f):
                    missing.append(f"{n}.{attr}")
    assert missing == [], f"{name}: no docstring on {missing}"


@pytest.mark.parametrize("cls", ["Solution", "Estimate", "RobustEstimate"])
def test_the_stub_documents_each_property_as_the_binary_does(cls: str) -> None:
    runtime = getattr(_planecam, cls)
    members = STUB_DOCS[cls]
    assert members[""], cls
    names = [n for n in dir(runtime) if not n.startswith("_")]
    assert set(names) == set(members) - {""}
    for n in names:
        stub_doc = " ".join((members[n] or "").split())
        binary_doc = " ".join((getattr(runtime, n).__doc__ or "").split())
        assert stub_doc, f"{cls}.{n}: no docstring in the stub"
        assert stub_doc == binary_doc, (
            f"{cls}.{n}: the stub says {stub_doc!r}, the binary {binary_doc!r}"
        )


# -- Args sections and defaults ------------------------------------------------------------


def args_section(doc: str) -> dict[str, str]:
    """The entries of a Google-style ``Args:`` section, name -> text (continuations joined)."""
    entries: dict[str, str] = {}
    current = None
    inside = False
    for line in inspect.cleandoc(doc).split("\n"):
        if line.strip() in ("Args:", "Arguments:", "Parameters:"):
            inside = True
            continue
        if not inside:
            continue
        if line and not line.startswith(" "):
            break  # the next section or paragraph
        m = re.match(r"^ {4}\*{0,2}(\w+)(?: \([^)]*\))?: ?(.*)$", line)
        if m:
            current = m.group(1)
            entries[current] = m.group(2)
        elif current and line.strip():
            entries[current] += " " + line.strip()
    return entries


VALUE = r"\([^()]*\)|\"[^\"]*\"|'[^']*'|[-+\w.]+"


def stated_default(text: str) -> str | None:
    m = re.search(rf"\(default ({VALUE})[),;]", text)
    return m.group(1) if m else None


def value_of(token: str) -> object:
    if re.fullmatch(r"[A-Z][A-Z0-9_]+", token):
        return getattr(_planecam, token)
    return ast.literal_eval(token)


def same(a: object, b: object) -> bool:
    if isinstance(a, list):
        a = tuple(a)
    if isinstance(b, list):
        b = tuple(b)
    return type(a) is type(b) and a == b or (isinstance(a, (int, float)) and a == b)


def documented_functions() -> list[tuple[str, Any, str]]:
    """(where, the callable, its docstring) for every public function and method with an Args
    section; the compiled ones with the stub's text and the binary's signature."""
    out = []
    for name, doc in STUB_DOCS.items():
        if isinstance(doc, str) and not name.startswith("_"):
            out.append((f"_planecam.{name}", getattr(_planecam, name), doc))
    for modname in PUBLIC_MODULES:
        try:
            mod = module(modname)
        except pytest.skip.Exception:
            continue
        for n in public_names(mod):
            obj = getattr(mod, n)
            if getattr(obj, "__module__", "") == "planecam._planecam":
                continue
            targets = [(n, obj)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                targets += [
                    (f"{n}.{a}", getattr(obj, a))
                    for a, v in vars(obj).items()
                    if not a.startswith("_")
                    and (inspect.isfunction(v) or isinstance(v, classmethod))
                ]
            for where, f in targets:
                doc = inspect.getdoc(f)
                if doc and args_section(doc):
                    out.append((f"{modname}.{where}", f, doc))
    return out


def test_the_args_parser():
    doc = """Title.

    Args:
        threshold: the inlier threshold, in px; about 3 to 4 times the
            pixel noise (default 3.0).
        alpha_range: (lo, hi) (default (0.5, 2.0)).

    Returns:
        Something.
    """
    entries = args_section(doc)
    assert list(entries) == ["threshold", "alpha_range"]
    assert stated_default(entries["threshold"]) == "3.0"
    assert value_of(stated_default(entries["alpha_range"]) or "") == (0.5, 2.0)
    assert not same(value_of("3.0"), 2.0)


def test_some_functions_are_documented_with_args():
    assert len(documented_functions()) >= 12


@pytest.mark.parametrize(
    "where,function,doc",
    documented_functions(),
    ids=lambda v: v if isinstance(v, str) and "." in v and " " not in v else "",
)
def test_stated_defaults_are_the_signatures(where: str, function: Any, doc: str) -> None:
    parameters = inspect.signature(function).parameters
    for name, text in args_section(doc).items():
        assert name in parameters, f"{where}: documents {name}, which it does not take"
        token = stated_default(text)
        default = parameters[name].default
        if token is not None:
            assert default is not inspect.Parameter.empty, f"{where}({name}): no default to state"
            assert same(value_of(token), default), (
                f"{where}({name}): the docstring says default {token}, the signature {default!r}"
            )


@pytest.mark.parametrize(
    "name", sorted(n for n, d in STUB_DOCS.items() if isinstance(d, str) and not n.startswith("_"))
)
def test_every_option_of_a_compiled_function_is_documented_with_its_default(name: str) -> None:
    entries = args_section(STUB_DOCS[name])
    parameters = inspect.signature(getattr(_planecam, name)).parameters
    if len(parameters) == 0:
        return
    assert set(entries) == set(parameters), (
        f"{name}: documented {sorted(entries)}, takes {sorted(parameters)}"
    )
    for p in parameters.values():
        if p.default not in (inspect.Parameter.empty, None) and p.name not in ("progress",):
            assert stated_default(entries[p.name]) is not None, (
                f"{name}({p.name}): say '(default ...)'"
            )


def test_constants_quoted_in_docstrings_are_the_cores():
    text = STUB.read_text(encoding="utf-8")
    quoted = re.findall(r"\b([A-Z][A-Z0-9_]{3,}) = ([-+\d.e]+)\b", text)
    assert quoted, "the stub quotes ALPHA_SIGMA = 0.005"
    for name, value in quoted:
        assert getattr(_planecam, name) == float(value), (name, value)


def test_the_constants_table_of_the_reference_has_the_values():
    page = (Path(__file__).resolve().parent.parent / "docs" / "api.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `([A-Z_]+)` \| (.*?) \|", page, re.M)
    assert len(rows) >= 6
    checked = 0
    for name, shown in rows:
        assert hasattr(planecam, name), name
        if "..." in shown:
            continue  # abridged
        value = ast.literal_eval(shown.strip("`"))
        assert same(value, getattr(planecam, name)), (name, shown, getattr(planecam, name))
        checked += 1
    assert checked >= 6
