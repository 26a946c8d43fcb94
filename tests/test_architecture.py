"""The package layers of docs/architecture.md, enforced over every module's imports.

A module may import its own package and the packages of lower layers, never a higher
one; no two modules import each other (directly or around a loop, TYPE_CHECKING imports
included); and a module imports
our own code at the top, not inside functions, so the dependency graph reads off the
file heads (TYPE_CHECKING blocks, the CLI's deferred command imports and lines marked
"imported on use", for a heavy optional dependency, excepted).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "gcs_planner"

#: lowest first; a package may import those of its own and of every earlier layer
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "types", "geo", "geoid", "fileio", "signing_key", "input_file", "outdir", "interrupts",
     "wording", "progress", "escape", "autopilot", "tlog"),
    ("towers",),
    ("scene",),
    ("planning",),
    ("config",),
    ("routing",),
    ("mission",),
    ("analysis",),
    ("link", "sim"),
    ("report",),
    ("app",),
    ("batch",),
    ("cli",),
)
#: peers in one layer that must not import each other
PEERS_APART = {("link", "sim"), ("sim", "link")}
RANK = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}


def _modules() -> dict[str, Path]:
    mods = {}
    for f in PKG.rglob("*.py"):
        parts = f.relative_to(PKG.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = f
    return mods


MODULES = _modules()


def _top(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def _resolve(name: str) -> str:
    while name not in MODULES and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def _imports(path: Path, typecheck: bool = False) -> list[tuple[str, int, bool]]:
    """(imported gcs_planner module, line, inside a function) for each import; with
    ``typecheck``, the imports of ``if TYPE_CHECKING:`` blocks too."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text)
    found: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, in_func: bool, in_typecheck: bool) -> None:
        for child in ast.iter_child_nodes(node):
            func = in_func or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            tc = in_typecheck or (isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test))
            on_use = isinstance(child, (ast.Import, ast.ImportFrom)) and "imported on use" in lines[child.lineno - 1]
            if on_use:
                pass  # an optional heavy dependency, imported where it is needed
            elif isinstance(child, ast.ImportFrom) and child.module and child.module.startswith("gcs_planner"):
                for alias in child.names:
                    full = f"{child.module}.{alias.name}"
                    found.append((full if full in MODULES else _resolve(child.module), child.lineno, func and not tc))
            elif isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.startswith("gcs_planner"):
                        found.append((_resolve(alias.name), child.lineno, func and not tc))
            if not tc or typecheck:
                visit(child, func, tc)

    visit(tree, False, False)
    return found


def test_every_package_has_a_layer() -> None:
    tops = {_top(m) for m in MODULES if _top(m)}
    assert tops <= set(RANK), f"packages without a layer in LAYERS: {sorted(tops - set(RANK))}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _top(m)))
def test_no_import_from_a_higher_layer(module: str) -> None:
    mine = _top(module)
    bad = []
    for target, line, _ in _imports(MODULES[module]):
        theirs = _top(target)
        if not theirs or theirs == mine:
            continue
        if RANK[theirs] > RANK[mine] or (mine, theirs) in PEERS_APART:
            bad.append(f"{MODULES[module].name}:{line} imports {target} ({theirs} is above {mine})")
    assert not bad, "\n".join(bad)


def test_no_import_loops() -> None:
    # TYPE_CHECKING imports count: a loop only the type checker sees is still two
    # modules that cannot be understood (nor moved) one without the other
    graph = {m: {t for t, _, _ in _imports(p, typecheck=True) if t != m} for m, p in MODULES.items()}
    # a package's __init__ re-exporting its submodules is not a loop with them
    for m in graph:
        graph[m] = {t for t in graph[m] if not t.startswith(m + ".")}
    loops = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                loops.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                dfs(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            dfs(m)
    assert not loops, "import loops:\n" + "\n".join(loops)


def test_own_code_is_imported_at_the_top() -> None:
    late = []
    for module, path in MODULES.items():
        if _top(module) == "cli":
            continue  # commands import their library on use, so `--help` stays fast
        late += [f"{path.relative_to(PKG.parent)}:{line} imports {t} inside a function"
                 for t, line, in_func in _imports(path) if in_func]
    assert not late, "\n".join(late)


def _private_imports(path: Path) -> list[tuple[str, int]]:
    """(module.name, line) for each ``_name`` a file imports from another of our modules."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("gcs_planner"):
            found += [(f"{node.module}.{a.name}", node.lineno) for a in node.names
                      if a.name.startswith("_") and not a.name.startswith("__")]
    return found


def test_no_module_imports_a_private_name_of_another() -> None:
    # a leading underscore is the module's promise that it may change the name alone
    crossed = [f"{path.relative_to(PKG.parent)}:{line} imports {name}"
               for path in MODULES.values() for name, line in _private_imports(path)]
    assert not crossed, "\n".join(crossed)


def test_the_private_name_check_sees_one(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("from gcs_planner.config.ledger.site import _TOWER_KEYS, ledger_site_data\n"
                 "from gcs_planner.geo import __doc__\n")
    assert _private_imports(f) == [("gcs_planner.config.ledger.site._TOWER_KEYS", 1)]


def _float_wraps(path: Path) -> list[int]:
    """Lines where a file wraps an angle with ``x % 360.0``: 360.0 for a tiny negative x."""
    return [node.lineno for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mod)
            and isinstance(node.right, ast.Constant) and node.right.value == 360.0
            and isinstance(node.right.value, float)]


def test_headings_are_wrapped_by_geo_wrap_360_only() -> None:
    # -1.3e-14 % 360.0 == 360.0: a heading outside [0, 360) (make test L9, 2026-12-22)
    wraps = [f"{path.relative_to(PKG.parent)}:{line} wraps with % 360.0, use geo.wrap_360"
             for module, path in MODULES.items() if module != "gcs_planner.geo"
             for line in _float_wraps(path)]
    assert not wraps, "\n".join(wraps)


def test_the_wrap_check_sees_one(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("a = (yaw + 1.0) % 360.0\nb = int(h * 100) % 36000\nc = n % 360\n")
    assert _float_wraps(f) == [1]
