#!/usr/bin/env python3
"""File-level import graph of each layer: import cycles, upward imports, logic in ``lib.rs``.

Layers checked (issue 16): the core crate (``crates/planecam/src``), the bindings crate
(``crates/planecam-python/src``) and the Python package (``python/planecam``). The source is
read as text (Rust) or parsed with :mod:`ast` (Python); nothing is built or imported.

Rust
    The module tree comes from ``mod x;`` declarations (``a.rs`` or ``a/mod.rs`` holds the
    children ``a/b.rs``) and inline ``mod x { ... }`` blocks. Comments, string, char and raw
    string literals are blanked out first. Edges come from ``use`` trees (nested braces,
    ``self``, globs, ``as``) and from every path in code that starts with ``crate``,
    ``$crate``, ``super``, ``self`` or with a child module (or a module imported by ``use``) of
    the current module. A path resolves to the file of the deepest module it names; the next
    segment is the item named. Paths of other crates (``planecam::...`` in the bindings,
    ``std``, ``nalgebra``, ...) are not edges.

    Test-only code is excluded from the graph entirely (it legitimately imports its parent):
    files named ``tests.rs``, modules declared under ``#[cfg(test)]`` (with their files and
    descendants) and every ``#[cfg(test)]`` item or block. They are listed in the report as
    excluded.

    An *upward import* is an edge from a file to an ancestor in the module tree (``lib.rs`` is
    the ancestor of every file) that names an item *defined* in that ancestor (``fn``,
    ``struct``, ``enum``, ``union``, ``trait``, ``type``, ``const``, ``static``,
    ``macro_rules!``, at the top level of the file). Naming a child module or a ``pub use``
    re-export through the parent is a sibling edge and fine. ``use super::*`` from an ancestor
    that defines items counts as upward.

    *Logic in lib.rs*: any top-level item of ``lib.rs`` other than ``mod``, ``use``,
    attributes and docs (``fn``, ``struct``, ``impl``, ``const``, macro invocations, ...).
    The one ``#[pymodule]`` function of the bindings is the registry and is allowed.

Python
    Edges from ``import planecam.x``, ``from planecam.x import y``, ``from . import x``,
    ``from .x import y``, ``from .. import y``, anywhere in the file (imports inside functions
    count); imports under ``if TYPE_CHECKING:`` do not. ``from P import name`` goes to the
    submodule ``P.name`` when that is a module file, otherwise to ``P``'s ``__init__.py``.
    Compiled modules (a ``.pyi`` stub with no ``.py``, or a ``.so``/``.pyd``) are leaves
    outside the graph. An *upward import* is an import of the ``__init__.py`` of the
    importer's own package or of an ancestor package, except from a ``__main__.py``: that is
    the package's entry script (``python -m package``), which stands above the package and runs
    it. Dynamic imports (``importlib``) are not seen.

Usage: ``python3 scripts/check_imports.py [--root DIR] [--json] [--layer core|bindings|python]``.
Exit status 0 when every checked layer is clean, 1 otherwise.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import sys
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# --------------------------------------------------------------------------------------------
# Results shared by both languages


@dataclass(frozen=True)
class Edge:
    """One import of ``target`` by ``source`` (files relative to the layer's root)."""

    source: str
    target: str
    line: int
    text: str
    item: str | None = None

    def where(self) -> str:
        return f"{self.source}:{self.line}"


@dataclass
class Layer:
    """The check of one layer: its graph and what is wrong with it."""

    name: str
    root: str
    files: list[str] = field(default_factory=list)
    edges: list[Edge] = field(default_factory=list)
    cycles: list[dict[str, Any]] = field(default_factory=list)
    upward: list[Edge] = field(default_factory=list)
    lib_logic: list[dict[str, Any]] = field(default_factory=list)
    excluded: list[str] = field(default_factory=list)
    unreachable: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not (self.cycles or self.upward or self.lib_logic)

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "root": self.root,
            "ok": self.ok,
            "files": self.files,
            "edge_count": len({(e.source, e.target) for e in self.edges}),
            "cycles": self.cycles,
            "upward": [edge_json(e) for e in self.upward],
            "lib_logic": self.lib_logic,
            "excluded_test_only": self.excluded,
            "unreachable": self.unreachable,
        }


def edge_json(e: Edge) -> dict[str, Any]:
    return {
        "from": e.source,
        "to": e.target,
        "line": e.line,
        "text": e.text,
        "item": e.item,
    }


def finish_graph(layer: Layer) -> None:
    """Fills ``layer.cycles`` from ``layer.edges``."""
    graph: dict[str, dict[str, Edge]] = {f: {} for f in layer.files}
    for e in layer.edges:
        if e.source == e.target:
            continue
        graph.setdefault(e.source, {}).setdefault(e.target, e)
        graph.setdefault(e.target, {})
    for comp in strongly_connected(graph):
        if len(comp) < 2:
            continue
        members = set(comp)
        paths = []
        covered: set[str] = set()
        for start in sorted(comp):
            if start in covered:
                continue
            cycle = shortest_cycle(graph, members, start)
            covered.update(e.source for e in cycle)
            paths.append([edge_json(e) for e in cycle])
        layer.cycles.append(
            {"files": sorted(comp), "paths": paths, "key_edges": key_edges(graph, members)}
        )
    layer.cycles.sort(key=lambda c: (-len(c["files"]), c["files"]))


def key_edges(graph: dict[str, dict[str, Edge]], members: set[str]) -> list[dict[str, Any]]:
    """The edges of a component whose removal alone shrinks it most (a hint for the refactor)."""
    if len(members) < 3:
        return []
    sub = {a: {b: e for b, e in graph[a].items() if b in members} for a in members}
    found = []
    for a in sorted(sub):
        for b in sorted(sub[a]):
            e = sub[a].pop(b)
            largest = max(len(c) for c in strongly_connected(sub))
            sub[a][b] = e
            if largest < len(members) - 1:
                found.append((largest, e))
    found.sort(key=lambda x: (x[0], x[1].source, x[1].target))
    return [dict(edge_json(e), largest_cycle_without=n) for n, e in found[:5]]


def strongly_connected(graph: dict[str, dict[str, Edge]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work: list[tuple[str, list[str]]] = [(root, sorted(graph[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, todo = work[-1]
            if todo:
                nxt = todo.pop(0)
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, sorted(graph[nxt])))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                out.append(comp)
    return out


def shortest_cycle(graph: dict[str, dict[str, Edge]], members: set[str], start: str) -> list[Edge]:
    """The shortest cycle through ``start`` inside one strongly connected component."""
    prev: dict[str, Edge] = {}
    queue = deque([start])
    seen = {start}
    while queue:
        node = queue.popleft()
        for nxt in sorted(graph[node]):
            if nxt not in members:
                continue
            if nxt == start:
                path = [graph[node][nxt]]
                while node != start:
                    e = prev[node]
                    path.append(e)
                    node = e.source
                return path[::-1]
            if nxt not in seen:
                seen.add(nxt)
                prev[nxt] = graph[node][nxt]
                queue.append(nxt)
    return []


# --------------------------------------------------------------------------------------------
# Rust

IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
CHAR_LITERAL = re.compile(r"b?'(?:\\(?:x[0-9a-fA-F]{2}|u\{[0-9a-fA-F]{1,6}\}|.)|[^\\'\n])'")
RAW_STRING = re.compile(r'b?r(#*)"')
ITEM_DEF = re.compile(
    r"\b(?:pub(?:\s*\([^)]*\))?\s+)?(?:(?:const|async|unsafe|extern(?:\s+\"[^\"]*\")?)\s+)*"
    rf"(fn|struct|enum|union|trait|type|const|static)\s+(?:mut\s+)?({IDENT})"
)
MACRO_RULES = re.compile(rf"\bmacro_rules!\s*({IDENT})")
PATH_IN_CODE = re.compile(rf"(?<![\w$:])(\$crate|{IDENT})((?:\s*::\s*{IDENT})+)")
CFG_TEST = re.compile(r"#\s*\[\s*cfg\s*\(\s*test\s*\)\s*\]")
MOD_DECL = re.compile(
    rf"(?<![\w$])(?:pub(?:\s*\([^)]*\))?\s+)?mod\s+({IDENT})\s*([;{{])",
)
USE_ITEM = re.compile(r"(?<![\w$])(?:pub(?:\s*\([^)]*\))?\s+)?use\s")
KEYWORDS = {
    "as",
    "break",
    "const",
    "continue",
    "else",
    "enum",
    "extern",
    "false",
    "fn",
    "for",
    "if",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "return",
    "static",
    "struct",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "while",
    "dyn",
}


def strip_rust(src: str) -> str:
    """``src`` with comments and literal contents replaced by spaces (newlines kept)."""
    out: list[str] = []
    i, n = 0, len(src)

    def blank(s: str) -> str:
        return "".join(c if c == "\n" else " " for c in s)

    while i < n:
        c = src[i]
        prev_ident = i > 0 and (src[i - 1].isalnum() or src[i - 1] == "_")
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(blank(src[i:j]))
            i = j
        elif src.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(src[i:j]))
            i = j
        elif not prev_ident and (m := RAW_STRING.match(src, i)):
            end = src.find('"' + m.group(1), m.end())
            end = n if end < 0 else end + 1 + len(m.group(1))
            out.append('"' + blank(src[i + 1 : end - 1]) + '"')
            i = end
        elif c == '"' or (c == "b" and not prev_ident and src.startswith('b"', i)):
            j = i + (2 if c == "b" else 1)
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            j = min(j + 1, n)
            out.append('"' + blank(src[i + 1 : j - 1]) + '"')
            i = j
        elif (c == "'" or (c == "b" and not prev_ident)) and (m := CHAR_LITERAL.match(src, i)):
            out.append(" " * (m.end() - i))
            i = m.end()
        else:
            out.append(c)
            i += 1
    return "".join(out)


def match_brace(text: str, open_at: int) -> int:
    """Index just past the ``}`` that closes the ``{`` at ``open_at`` (text already stripped)."""
    depth = 0
    for j in range(open_at, len(text)):
        if text[j] == "{":
            depth += 1
        elif text[j] == "}":
            depth -= 1
            if depth == 0:
                return j + 1
    return len(text)


def skip_attributes(text: str, i: int) -> int:
    """Index of the first non-attribute, non-space character from ``i``."""
    n = len(text)
    while True:
        while i < n and text[i].isspace():
            i += 1
        if text.startswith("#", i):
            j = i + 1
            while j < n and text[j].isspace():
                j += 1
            if j < n and text[j] == "!":
                j += 1
            if j < n and text[j] == "[":
                depth = 0
                while j < n:
                    if text[j] == "[":
                        depth += 1
                    elif text[j] == "]":
                        depth -= 1
                        if depth == 0:
                            break
                    j += 1
                i = j + 1
                continue
        return i


def item_end(text: str, i: int) -> int:
    """End of the item starting at ``i``: past its ``;`` or its brace block, whichever first."""
    depth_paren = 0
    for j in range(i, len(text)):
        ch = text[j]
        if ch in "([":
            depth_paren += 1
        elif ch in ")]":
            depth_paren -= 1
        elif ch == ";" and depth_paren <= 0:
            return j + 1
        elif ch == "{" and depth_paren <= 0:
            end = match_brace(text, j)
            k = end
            while k < len(text) and text[k].isspace():
                k += 1
            # `use a::{b, c};`, `const X: T = T { .. };`: the `;` belongs to the item.
            return k + 1 if text.startswith(";", k) else end
    return len(text)


@dataclass
class RustFile:
    path: Path
    rel: str
    module: tuple[str, ...]
    src: str
    text: str
    lines: list[str]
    test_spans: list[tuple[int, int]] = field(default_factory=list)
    # Inline (non-file) modules: (start, end, full module path).
    inline: list[tuple[int, int, tuple[str, ...]]] = field(default_factory=list)
    defined: dict[str, int] = field(default_factory=dict)
    reexported: set[str] = field(default_factory=set)

    def line_of(self, pos: int) -> int:
        return self.text.count("\n", 0, pos) + 1

    def in_test(self, pos: int) -> bool:
        return any(a <= pos < b for a, b in self.test_spans)

    def module_at(self, pos: int) -> tuple[str, ...]:
        best = self.module
        for a, b, mod in self.inline:
            if a <= pos < b and len(mod) > len(best):
                best = mod
        return best


def depth_zero(text: str) -> list[bool]:
    """Per character: whether it is outside every brace block."""
    flags = []
    depth = 0
    for ch in text:
        if ch == "}":
            depth -= 1
        flags.append(depth == 0)
        if ch == "{":
            depth += 1
    return flags


def parse_use_tree(body: str, base: int) -> list[tuple[list[str], str | None, int]]:
    """Leaves of a use tree: (segments, alias, offset). ``body`` is the text after ``use``."""
    tokens = [
        (m.group(0), base + m.start()) for m in re.finditer(rf"\$crate|{IDENT}|::|[{{}},*]", body)
    ]
    leaves: list[tuple[list[str], str | None, int]] = []
    pos = 0

    def tree(prefix: list[str]) -> None:
        nonlocal pos
        segs = list(prefix)
        where = tokens[pos][1] if pos < len(tokens) else base
        while pos < len(tokens):
            tok, at = tokens[pos]
            if tok == "::":
                pos += 1
            elif tok == "{":
                pos += 1
                while pos < len(tokens) and tokens[pos][0] != "}":
                    if tokens[pos][0] == ",":
                        pos += 1
                        continue
                    tree(segs)
                pos += 1
                return
            elif tok == "*":
                leaves.append((segs + ["*"], None, at))
                pos += 1
                return
            elif tok in {",", "}"}:
                break
            elif tok == "as":
                alias = tokens[pos + 1][0] if pos + 1 < len(tokens) else None
                pos += 2
                leaves.append((segs, alias, where))
                return
            else:
                segs.append(tok)
                where = at
                pos += 1
        leaves.append((segs, None, where))

    while pos < len(tokens):
        if tokens[pos][0] == ",":
            pos += 1
            continue
        tree([])
    return leaves


class RustCrate:
    """The module tree and the import graph of one crate's ``src/``."""

    def __init__(self, src_dir: Path, name: str) -> None:
        self.src_dir = src_dir
        self.layer = Layer(name=name, root=str(src_dir))
        self.files: dict[str, RustFile] = {}
        # Module path -> (file rel path, test-only).
        self.modules: dict[tuple[str, ...], tuple[str, bool]] = {}
        root = next((src_dir / f for f in ("lib.rs", "main.rs") if (src_dir / f).exists()), None)
        if root is None:
            raise FileNotFoundError(f"no lib.rs or main.rs in {src_dir}")
        self.root_rel = root.name
        self.load(root, (), test=False)
        all_rs = sorted(p.relative_to(src_dir).as_posix() for p in src_dir.rglob("*.rs"))
        reached = {rel for rel, _ in self.modules.values()}
        self.layer.unreachable = [r for r in all_rs if r not in reached]

    def rel(self, p: Path) -> str:
        return p.relative_to(self.src_dir).as_posix()

    def load(self, path: Path, module: tuple[str, ...], test: bool) -> None:
        rel = self.rel(path)
        test = test or path.name == "tests.rs"
        self.modules[module] = (rel, test)
        if test:
            self.layer.excluded.append(rel)
        src = path.read_text(encoding="utf-8")
        text = strip_rust(src)
        rf = RustFile(path, rel, module, src, text, src.splitlines())
        self.files[rel] = rf
        for m in CFG_TEST.finditer(text):
            start = skip_attributes(text, m.end())
            rf.test_spans.append((m.start(), item_end(text, start)))
        if path.name in {"lib.rs", "main.rs", "mod.rs"}:
            child_dir = path.parent
        else:
            child_dir = path.parent / path.stem
        self.declare_children(rf, text, 0, len(text), module, child_dir, test)
        top = depth_zero(text)
        for m in ITEM_DEF.finditer(text):
            if top[m.start()] and not rf.in_test(m.start()):
                if m.group(1) == "const" and m.group(2) == "fn":
                    continue
                rf.defined.setdefault(m.group(2), rf.line_of(m.start()))
        for m in MACRO_RULES.finditer(text):
            if top[m.start()] and not rf.in_test(m.start()):
                rf.defined.setdefault(m.group(1), rf.line_of(m.start()))

    def declare_children(
        self,
        rf: RustFile,
        text: str,
        lo: int,
        hi: int,
        module: tuple[str, ...],
        child_dir: Path,
        test: bool,
    ) -> None:
        """Declares the modules in ``text[lo:hi]`` (one brace level) as children of ``module``."""
        i = lo
        while i < hi:
            m = MOD_DECL.search(text, i, hi)
            if m is None:
                return
            name = m.group(1)
            child = module + (name,)
            child_test = test or rf.in_test(m.start())
            if m.group(2) == ";":
                for cand in (child_dir / f"{name}.rs", child_dir / name / "mod.rs"):
                    if cand.exists():
                        self.load(cand, child, child_test)
                        break
                i = m.end()
            else:
                end = match_brace(text, m.end() - 1)
                self.modules[child] = (rf.rel, child_test)
                rf.inline.append((m.start(), end, child))
                self.declare_children(
                    rf, text, m.end(), end - 1, child, child_dir / name, child_test
                )
                i = end

    # -- resolution ------------------------------------------------------------------------

    def absolute(
        self, segs: list[str], current: tuple[str, ...], aliases: dict[str, tuple[str, ...]]
    ) -> list[str] | None:
        """Segments from the crate root, or None when the path leaves the crate."""
        if not segs:
            return None
        head = segs[0]
        if head in {"crate", "$crate"}:
            return segs[1:]
        if head in {"super", "self"}:
            base = list(current)
            k = 0
            while k < len(segs) and segs[k] in {"super", "self"}:
                if segs[k] == "super":
                    if not base:
                        return None
                    base.pop()
                k += 1
            return base + segs[k:]
        if current + (head,) in self.modules:
            return list(current) + segs
        if head in aliases:
            return list(aliases[head]) + segs[1:]
        return None

    def resolve(self, abs_segs: list[str]) -> tuple[tuple[str, ...], str | None]:
        """The deepest module named by the path, and the item named after it."""
        k = 0
        while k < len(abs_segs) and tuple(abs_segs[: k + 1]) in self.modules:
            k += 1
        mod = tuple(abs_segs[:k])
        item = abs_segs[k] if k < len(abs_segs) else None
        return mod, item

    # -- edges -----------------------------------------------------------------------------

    def collect(self) -> Layer:
        layer = self.layer
        layer.files = sorted(rel for rel, rf in self.files.items() if rel not in layer.excluded)
        for rf in self.files.values():
            if rf.rel in layer.excluded:
                continue
            self.collect_file(rf)
        finish_graph(layer)
        self.find_upward()
        self.find_lib_logic()
        return layer

    def add(self, rf: RustFile, pos: int, abs_segs: list[str], use: bool = False) -> None:
        mod, item = self.resolve(abs_segs)
        target, test = self.modules[mod]
        if test or target == rf.rel:
            return
        line = rf.line_of(pos)
        text = rf.lines[line - 1].strip() if line - 1 < len(rf.lines) else ""
        self.layer.edges.append(Edge(rf.rel, target, line, text, item))

    def collect_file(self, rf: RustFile) -> None:
        text = rf.text
        use_spans: list[tuple[int, int]] = []
        aliases: dict[str, tuple[str, ...]] = {}
        top = depth_zero(text)
        for m in USE_ITEM.finditer(text):
            end = text.find(";", m.end())
            end = len(text) if end < 0 else end
            use_spans.append((m.start(), end))
            if rf.in_test(m.start()):
                continue
            current = rf.module_at(m.start())
            is_pub = text[m.start() : m.end()].lstrip().startswith("pub")
            for segs, alias, at in parse_use_tree(text[m.end() : end], m.end()):
                if segs and segs[-1] == "self":
                    segs = segs[:-1]
                if is_pub and top[m.start()] and segs:
                    name = alias or segs[-1]
                    if name not in {"*", "self"}:
                        rf.reexported.add(name)
                abs_segs = self.absolute(segs, current, aliases)
                if abs_segs is None:
                    continue
                if segs and segs[-1] != "*" and tuple(abs_segs) in self.modules:
                    aliases[alias or segs[-1]] = tuple(abs_segs)
                self.add(rf, at, abs_segs, use=True)
        for m in PATH_IN_CODE.finditer(text):
            pos = m.start()
            if rf.in_test(pos) or any(a <= pos < b for a, b in use_spans):
                continue
            head = m.group(1)
            if head in KEYWORDS:
                continue
            segs = [head] + re.findall(IDENT, m.group(2))
            abs_segs = self.absolute(segs, rf.module_at(pos), aliases)
            if abs_segs is None:
                continue
            self.add(rf, pos, abs_segs)

    def ancestors(self, rel: str) -> set[str]:
        module = self.files[rel].module
        return {self.modules[module[:k]][0] for k in range(len(module))}

    def find_upward(self) -> None:
        seen: set[tuple[str, str, str | None]] = set()
        for e in self.layer.edges:
            if e.target not in self.ancestors(e.source) or e.item is None:
                continue
            target = self.files[e.target]
            if e.item == "*":
                upward = bool(target.defined)
            else:
                upward = e.item in target.defined and e.item not in target.reexported
            key = (e.source, e.target, e.item)
            if upward and key not in seen:
                seen.add(key)
                self.layer.upward.append(e)

    def find_lib_logic(self) -> None:
        rf = self.files[self.root_rel]
        text = rf.text
        i, n = 0, len(text)
        while i < n:
            start = skip_attributes(text, i)
            if start >= n:
                break
            attrs = text[i:start]
            end = item_end(text, start)
            head = re.sub(r"\s+", " ", text[start:end].split("{")[0].split(";")[0]).strip()
            i = end
            if rf.in_test(start):
                continue
            word = re.sub(r"^pub(?:\s*\([^)]*\))?\s+", "", head)
            if re.match(r"(mod|use|extern crate)\b", word):
                continue
            if "pymodule" in attrs and word.startswith("fn "):
                continue
            line = rf.line_of(start)
            m = re.match(
                rf"(?:(?:const|async|unsafe|extern\s*\"[^\"]*\")\s+(?=fn|unsafe|async|extern))*"
                rf"(\w+!?)\s*({IDENT})?",
                word,
            )
            kind = m.group(1) if m else word.split(" ")[0]
            name = (m.group(2) if m else None) or ""
            if kind.endswith("!") and kind != "macro_rules!":
                kind, name = "macro invocation", kind
            elif kind not in {
                "fn",
                "struct",
                "enum",
                "union",
                "trait",
                "type",
                "const",
                "static",
                "impl",
                "macro_rules!",
            }:
                # A path macro call such as `result::some_macro!(...)`.
                mm = re.match(rf"((?:{IDENT}\s*::\s*)*{IDENT}\s*!)", word)
                kind, name = ("macro invocation", mm.group(1)) if mm else ("item", head[:40])
            if kind == "impl":
                name = head[len("impl") :].strip()
            self.layer.lib_logic.append(
                {"file": rf.rel, "line": line, "kind": kind, "name": name, "text": head[:80]}
            )


def check_rust_crate(src_dir: Path, name: str = "rust") -> Layer:
    return RustCrate(Path(src_dir), name).collect()


# --------------------------------------------------------------------------------------------
# Python


def is_type_checking(test: ast.expr) -> bool:
    if isinstance(test, ast.Name):
        return test.id == "TYPE_CHECKING"
    if isinstance(test, ast.Attribute):
        return test.attr == "TYPE_CHECKING"
    return False


def imports(tree: ast.AST) -> list[ast.stmt]:
    """Every import statement outside ``if TYPE_CHECKING:`` blocks."""
    found: list[ast.stmt] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
            return
        if isinstance(node, ast.If) and is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def check_python_package(pkg_dir: Path, name: str = "python") -> Layer:
    pkg_dir = Path(pkg_dir)
    top = pkg_dir.name
    base = pkg_dir.parent
    layer = Layer(name=name, root=str(pkg_dir))
    modules: dict[str, Path] = {}
    compiled: set[str] = set()
    for p in sorted(pkg_dir.rglob("*")):
        if "__pycache__" in p.parts or not p.is_file():
            continue
        parts = list(p.relative_to(base).with_suffix("").parts)
        if p.suffix == ".py":
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = p
        elif p.suffix in {".pyi", ".so", ".pyd"}:
            # `_x.cpython-311-x86_64-linux-gnu.so`: the module name ends at the first dot.
            parts[-1] = parts[-1].split(".")[0]
            compiled.add(".".join(parts))
    compiled -= set(modules)

    def rel(p: Path) -> str:
        return p.relative_to(pkg_dir).as_posix()

    def is_package(mod: str) -> bool:
        return modules[mod].name == "__init__.py"

    layer.files = sorted(rel(p) for p in modules.values())
    for mod, path in modules.items():
        src = path.read_text(encoding="utf-8")
        lines = src.splitlines()
        tree = ast.parse(src, filename=str(path))
        package = mod if is_package(mod) else mod.rpartition(".")[0]
        targets: list[tuple[str, int, str | None]] = []
        for node in imports(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    targets.append((alias.name, node.lineno, None))
                continue
            assert isinstance(node, ast.ImportFrom)
            if node.level:
                parts = package.split(".")
                if node.level - 1 > len(parts) - 1:
                    continue
                parts = parts[: len(parts) - (node.level - 1)]
                origin = ".".join(parts + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            for alias in node.names:
                sub = f"{origin}.{alias.name}"
                if sub in modules or sub in compiled:
                    targets.append((sub, node.lineno, None))
                else:
                    targets.append((origin, node.lineno, alias.name))
        for target, line, item in targets:
            if not (target == top or target.startswith(top + ".")):
                continue
            parts = target.split(".")
            while parts and ".".join(parts) not in modules:
                if ".".join(parts) in compiled:
                    parts = []
                    break
                parts.pop()
            if not parts:
                continue
            resolved = ".".join(parts)
            if resolved == mod:
                continue
            text = lines[line - 1].strip() if line - 1 < len(lines) else ""
            e = Edge(rel(path), rel(modules[resolved]), line, text, item)
            layer.edges.append(e)
            entry_script = mod.endswith(".__main__")
            if is_package(resolved) and mod.startswith(resolved + ".") and not entry_script:
                layer.upward.append(e)
    finish_graph(layer)
    return layer


# --------------------------------------------------------------------------------------------
# Report


def report(layers: list[Layer]) -> str:
    out: list[str] = []
    for layer in layers:
        status = "clean" if layer.ok else "PROBLEMS"
        edges = len({(e.source, e.target) for e in layer.edges})
        out.append(
            f"== {layer.name}: {layer.root} ({len(layer.files)} files, {edges} edges): {status}"
        )
        if layer.excluded:
            out.append(f"   test-only, excluded: {', '.join(layer.excluded)}")
        if layer.unreachable:
            out.append(f"   not in the module tree: {', '.join(layer.unreachable)}")
        for c in layer.cycles:
            out.append(f"-- import cycle among {len(c['files'])} files: {', '.join(c['files'])}")
            for path in c["paths"]:
                chain = " -> ".join([e["from"] for e in path] + [path[0]["from"]])
                out.append(f"   cycle: {chain}")
                for e in path:
                    out.append(f"      {e['from']}:{e['line']}: {e['text']}")
            for e in c["key_edges"]:
                n = e["largest_cycle_without"]
                left = f"the largest cycle left has {n} files" if n > 1 else "no cycle is left"
                out.append(f"   without {e['from']} -> {e['to']} ({e['from']}:{e['line']}): {left}")
        if layer.upward:
            out.append(f"-- upward imports ({len(layer.upward)}):")
            for e in layer.upward:
                item = f" [{e.item}]" if e.item else ""
                out.append(f"   {e.source} -> {e.target}{item}  ({e.where()}: {e.text})")
        if layer.lib_logic:
            out.append(f"-- logic in lib.rs ({len(layer.lib_logic)} items):")
            for it in layer.lib_logic:
                out.append(f"   {it['file']}:{it['line']}: {it['kind']} {it['name']}")
        out.append("")
    bad = [layer.name for layer in layers if not layer.ok]
    out.append("all layers clean" if not bad else f"problems in: {', '.join(bad)}")
    return "\n".join(out)


LAYERS = {
    "core": ("rust", "crates/planecam/src"),
    "bindings": ("rust", "crates/planecam-python/src"),
    "python": ("python", "python/planecam"),
}


def check(root: Path, names: list[str] | None = None) -> list[Layer]:
    layers = []
    for name in names or list(LAYERS):
        kind, sub = LAYERS[name]
        path = root / sub
        if kind == "rust":
            layers.append(check_rust_crate(path, name))
        else:
            layers.append(check_python_package(path, name))
    return layers


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--root",
        type=Path,
        default=Path(__file__).resolve().parent.parent,
        help="repository root (default: the one holding this script)",
    )
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.add_argument(
        "--layer", action="append", choices=sorted(LAYERS), help="check only this layer"
    )
    args = parser.parse_args(argv)
    layers = check(args.root, args.layer)
    if args.json:
        data = {"ok": all(la.ok for la in layers), "layers": [la.to_json() for la in layers]}
        print(json.dumps(data, indent=2))
    else:
        print(report(layers))
    return 0 if all(la.ok for la in layers) else 1


if __name__ == "__main__":
    sys.exit(main())
