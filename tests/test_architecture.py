"""The package is a house in layers, and docs/architecture.md is its directory listing.

Layers, lowest first (mjfinger/<layer>/): each module imports only from its own layer
or lower ones, the import graph has no cycle, and imports inside functions (read as
well as those at the top of a file) are only of heavy optional packages. The doc lists
every module and data file once, none missing, none that is not there."""

import ast
import re

from mjfinger.core.assets import PACKAGE_DIR
from mjfinger.study.docgen import REPO

LAYERS = ("core", "io", "model", "fitting", "config", "dynamics", "output", "study")
"""mjfinger's subpackages in import order; the root package's names (mjfinger/__init__.py)
sit below all of them, cli.py, __main__.py and the `python -m` aliases above."""

LAZY_ALLOWED = {"matplotlib", "mpl_toolkits", "PIL", "mediapy", "imageio_ffmpeg", "opensim", "dask", "distributed",
                "tqdm", "SALib", "pyarrow", "pandas", "dm_control", "scipy", "highspy"}  # scipy.interpolate: 1 s of start-up
"""Packages a function may import when it runs: heavy (seconds, hundreds of MB) or optional."""


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in PACKAGE_DIR.rglob("*.py"):
        rel = path.relative_to(PACKAGE_DIR.parent).with_suffix("")
        if rel.parts[1] in ("data", "models", "experiments") or "__pycache__" in rel.parts:
            continue
        name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        out[name] = ast.parse(path.read_text())
    return out


def _layer(module: str) -> int:
    parts = module.split(".")
    if module == "mjfinger":
        return -1
    if len(parts) >= 3 or (len(parts) == 2 and parts[1] in LAYERS):
        return LAYERS.index(parts[1])
    return len(LAYERS)  # mjfinger.cli, mjfinger.__main__, the aliases


FACADE = ("mjfinger", "mjfinger.api")
"""The one import that goes up: the root package's module __getattr__ loads the facade
mjfinger.api (run, capability, moment_arms) on first use, so `import mjfinger` stays light
(tests/test_api.py checks that it does)."""


def _imports(modules: dict[str, ast.Module]) -> dict[str, list[tuple[str, int, bool]]]:
    """module -> [(mjfinger module it imports, line, inside a function)], the FACADE edge left out."""
    out = {}
    for name, tree in modules.items():
        in_function = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                       for n in ast.walk(f)}
        edges = []
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                           for a in node.names]
            edges += [(t, node.lineno, id(node) in in_function) for t in targets if (name, t) != FACADE]
        out[name] = edges
    return out


def test_the_layers_import_downward_only():
    modules = _modules()
    upward = [f"{m}:{line} imports {t} ({LAYERS[_layer(t)] if _layer(t) < len(LAYERS) else 'top'})"
              for m, edges in _imports(modules).items() for t, line, _ in edges
              if t.startswith("mjfinger") and t in modules and _layer(t) > _layer(m)]
    assert not upward, upward
    assert {m.split(".")[1] for m in modules if m.count(".") >= 2} == set(LAYERS), "a subpackage not in LAYERS"


def test_the_import_graph_has_no_cycle():
    modules = _modules()
    graph = {m: {t for t, _, _ in edges if t in modules and t != m and t != "mjfinger"}
             for m, edges in _imports(modules).items()}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for t in sorted(graph[m]):
            if state.get(t) == "open":
                cycles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t, stack + [t])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


def test_imports_inside_functions_are_only_of_heavy_optional_packages():
    lazy = [f"{m}:{line} imports {t}" for m, edges in _imports(_modules()).items() for t, line, inside in edges
            if inside and t.split(".")[0] not in LAZY_ALLOWED]
    assert not lazy, lazy


def test_a_synthetic_upward_import_and_cycle_are_caught(monkeypatch):
    """The checks above can fail: an added upward import and a two-module cycle are found."""
    real = _modules()
    fake = dict(real)
    fake["mjfinger.core.params"] = ast.parse("from mjfinger.study import batch\n")
    fake["mjfinger.study.batch"] = ast.parse("from mjfinger.core import params\n")
    monkeypatch.setattr(__import__(__name__), "_modules", lambda: fake)
    edges = _imports(fake)
    assert any(t == "mjfinger.study.batch" and _layer(t) > _layer("mjfinger.core.params")
               for t, _, _ in edges["mjfinger.core.params"])
    try:
        test_the_import_graph_has_no_cycle()
    except AssertionError as exc:
        assert "mjfinger.core.params" in str(exc)
    else:
        raise AssertionError("the cycle was not found")


def test_the_architecture_doc_lists_every_module_once():
    text = (REPO / "docs" / "architecture.md").read_text()
    listed = re.findall(r"^- `(mjfinger/[^`]+)`: \S", text, re.M)
    assert len(listed) == len(set(listed)), "a module listed twice"
    root = PACKAGE_DIR.parent
    tree = {p.relative_to(root).as_posix() for p in PACKAGE_DIR.rglob("*.py")
            if p.relative_to(PACKAGE_DIR).parts[0] not in ("models", "experiments") and "__pycache__" not in p.parts}
    tree |= {p.relative_to(root).as_posix() for p in (PACKAGE_DIR / "data").glob("*.toml")}
    assert set(listed) == tree, {"not listed": sorted(tree - set(listed)), "not in the tree": sorted(set(listed) - tree)}


MAX_MODULE_LINES = 600  # a module one reader can hold; past it, a stage has two jobs
MAX_FUNCTION_LINES = 120  # a function is split by what it does before it reaches this


def test_no_module_or_function_is_too_big():
    too_big = []
    for path in PACKAGE_DIR.rglob("*.py"):
        if path.relative_to(PACKAGE_DIR).parts[0] in ("models", "experiments"):
            continue
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            too_big.append(f"{path.name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    too_big.append(f"{path.name}:{node.lineno} {node.name}: {n} lines")
    assert not too_big, too_big


def test_every_public_definition_has_a_docstring():
    """The API's readers meet it through its docstrings (help(), an editor's hover): every public top-level function and
    class, and every public method of a public class, says what it does or returns."""
    missing = []
    for path in PACKAGE_DIR.rglob("*.py"):
        rel = path.relative_to(PACKAGE_DIR)
        if rel.parts[0] in ("data", "models", "experiments") or "__pycache__" in rel.parts:
            continue
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_") and ast.get_docstring(node) is None:
                missing.append(f"{rel}:{node.lineno} {node.name}")
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                missing += [f"{rel}:{sub.lineno} {node.name}.{sub.name}" for sub in node.body
                            if isinstance(sub, ast.FunctionDef) and not sub.name.startswith("_") and ast.get_docstring(sub) is None]
    assert not missing, missing
