"""The import graph of condperc: no cycle between files, the library never imports the CLI.

The graph is read from the source with :mod:`ast` (nothing is imported), so
an import hidden inside a function counts as much as one at the top of a
file.  Importing ``condperc.a.b`` also runs ``condperc/a/__init__.py``, so
an import of a module of another subpackage is an edge to that subpackage's
``__init__`` too.  See docs/api-conventions.md, section 8.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: A command-line flag in a message: ``--out``, ``--max-memory``.
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]+")
PACKAGE = ROOT / "condperc"

#: Third-party modules that a library function may import inside its body,
#: because they are optional (``condperc[spice]``, ``[distributed]``, ``[fast]``,
#: ``[cholmod]``) or heavy enough that ``import condperc`` should not load them.
LAZY_ALLOWED = ("PySpice", "dask", "distributed", "pyamg", "sksparse", "qdldl", "matplotlib",
                "cycler", "PIL", "pint", "pandas", "xarray", "fcntl", "scipy.optimize",
                "scipy.stats", "scipy.interpolate", "scipy.integrate", "scipy.special",
                "scipy.linalg")


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package) for every module of condperc."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_package)
    return out


MODULES = _modules()


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _function_local(tree: ast.AST) -> set[int]:
    """ids of the import statements inside a function body."""
    inside = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            inside.update(id(sub) for sub in ast.walk(node)
                          if isinstance(sub, (ast.Import, ast.ImportFrom)))
    return inside


@functools.cache
def _imports(module: str) -> tuple[tuple[str, str, bool], ...]:
    """(imported module, statement, is function-local) of every import in ``module``.

    Parsed once per session: four tests walk every module.
    """
    return tuple(_parse_imports(module))


def _parse_imports(module: str):
    path, is_package = MODULES[module]
    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source)
    local = _function_local(tree)
    lines = source.splitlines()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, module, is_package)
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                     for a in node.names]
        else:
            continue
        text = "\n".join(lines[node.lineno - 1 - 1:node.end_lineno])  # with the line above
        for name in names:
            yield name, text, id(node) in local


def _graph() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {m: set() for m in MODULES}
    for module in MODULES:
        for name, _, _ in _imports(module):
            target = name
            while target and target not in MODULES and "." in target:
                target = target.rsplit(".", 1)[0]
            if target not in MODULES or target == module:
                continue
            edges[module].add(target)
            parts = target.split(".")
            for i in range(2, len(parts)):  # the subpackages' __init__ run first
                package = ".".join(parts[:i])
                if package in MODULES and not (module == package
                                               or module.startswith(package + ".")):
                    edges[module].add(package)
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _in(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _library(module: str) -> bool:
    return not (_in(module, "condperc.cli") or module == "condperc.__main__")


def test_the_walker_finds_the_modules_and_a_cycle():
    # the checks below are only as good as the walker: it sees the packages,
    # resolves relative imports and finds a cycle in a graph that has one
    assert {"condperc", "condperc.experiment._engine", "condperc.cli.main"} <= set(MODULES)
    edges = _graph()
    assert "condperc._params" in edges["condperc.experiment._engine"]
    assert "condperc.circuit" in edges["condperc.experiment._task"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_between_files():
    assert _cycles(_graph()) == []


def test_the_library_never_imports_the_command_line():
    upward = sorted((m, name) for m in MODULES if _library(m)
                    for name, _, _ in _imports(m) if _in(name, "condperc.cli"))
    assert upward == []


def test_functions_import_only_optional_or_heavy_modules():
    # a condperc module imported inside a function hides a cycle; a third-party
    # one is allowed when optional or heavy, and says so in a comment
    bad = []
    for module in MODULES:
        for name, text, local in _imports(module):
            if not local:
                continue
            allowed = any(_in(name, lazy) for lazy in LAZY_ALLOWED)
            if not allowed or "#" not in text:
                bad.append(f"{module}: {text.splitlines()[-1].strip()}")
    assert bad == []


def test_library_errors_and_log_lines_never_name_a_command_line_flag():
    # the library names its arguments (out, force=True); condperc.cli.main.as_flags
    # turns them into flags at the command line
    found = []
    for module, (path, _) in MODULES.items():
        if not _library(module):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                where = node.exc
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr in ("warning", "warn", "info", "error")):
                where = node
            else:
                continue
            for const in ast.walk(where):
                if (isinstance(const, ast.Constant) and isinstance(const.value, str)
                        and FLAG.search(const.value)):
                    found.append(f"{module}:{node.lineno}: {FLAG.findall(const.value)}")
    assert found == []


def test_the_flag_check_sees_a_flag():
    assert FLAG.findall("choose another --out folder; x--y stays") == ["--out"]
