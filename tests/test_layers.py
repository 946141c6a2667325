"""The package's layers (issue #15, item 1; docs/architecture.md).

No module imports from a layer above its own, at module level or inside a
function.  Imports inside functions ("lazy" imports) are allowed only for the
heavy optional packages of :data:`LAZY_OK`, each with a ``#`` comment on its
line or the line above saying why.  The walk reads every module's source (its
AST), so it also sees imports in functions that no test calls.
"""

from __future__ import annotations

import ast
import io
import tokenize
from dataclasses import dataclass
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "parcc"

#: Layer of each module, by name prefix; the longest matching prefix wins.
#: Modules of one layer may import each other.  Every ``cli`` module sits on
#: top; ``parcc`` itself (``__init__.py``, the re-exports) is above everything.
LAYERS: dict[str, int] = {
    "parcc.errors": 0,
    "parcc.limits": 0,
    "parcc.geometry": 0,
    "parcc.version": 0,
    "parcc.arguments": 0,
    "parcc.scene": 1,
    "parcc.logic": 2,
    "parcc.check": 3,
    "parcc.infer": 4,
    "parcc.plan": 4,
    "parcc.io": 5,
    "parcc.fidelity": 5,
    "parcc.testing": 5,
    "parcc.studio": 6,
    "parcc.report": 6,
    "parcc.scale": 6,
    "parcc.cli": 7,
    "parcc.cliutil": 7,
    "parcc.__main__": 7,
}
CLI_LAYER = 7
TOP_LAYER = 8

#: Packages that may be imported inside a function: heavy to import, and each
#: needed by one part only (an optional extra, or the solver of one feature).
LAZY_OK = frozenset(
    {"ortools", "matplotlib", "fastapi", "uvicorn", "starlette", "scipy", "playwright", "PIL", "dask", "pyarrow"}
)

#: Violations in files whose owners have not cut them yet, as
#: (file under src/, imported module, what is wrong).  Remove an entry when it
#: is fixed; the test fails on entries that no longer occur, so the list only
#: shrinks.
KNOWN: frozenset[tuple[str, str, str]] = frozenset()


def layer(module: str) -> int:
    """The layer of a module of the package (KeyError for an unknown one)."""
    if module == "parcc":
        return TOP_LAYER
    if module.rsplit(".", 1)[-1] == "cli":
        return CLI_LAYER
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len, default=None)
    if best is None:
        raise KeyError(module)
    return LAYERS[best]


def module_name(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _is_module(name: str) -> bool:
    rel = Path(*name.split("."))
    return (SRC / rel).with_suffix(".py").is_file() or (SRC / rel / "__init__.py").is_file()


@dataclass(frozen=True)
class Found:
    file: str        # path under src/
    line: int
    target: str      # the imported module (absolute)
    problem: str     # "upward" or "lazy"
    detail: str

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.file, self.target, self.problem)

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.detail}"


def _targets(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    """The absolute names of the modules an import statement loads."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level == 0:
        base = node.module or ""
    else:
        package = module if is_package else module.rpartition(".")[0]
        parts = package.split(".")
        parts = parts[: len(parts) - (node.level - 1)]
        base = ".".join(parts + ([node.module] if node.module else []))
    # ``from pkg import sub`` loads the submodule; ``from mod import name`` loads mod.
    subs = [f"{base}.{a.name}" for a in node.names if _is_module(f"{base}.{a.name}")]
    return subs or [base]


def _comment_lines(source: str) -> set[int]:
    tokens = tokenize.generate_tokens(io.StringIO(source).readline)
    return {t.start[0] for t in tokens if t.type == tokenize.COMMENT}


def scan(source: str, module: str, file: str, is_package: bool = False) -> list[Found]:
    """Every layer violation in one module's source."""
    tree = ast.parse(source)
    comments = _comment_lines(source)
    own = layer(module)
    found: list[Found] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for target in _targets(node, module, is_package):
                top = target.split(".")[0]
                if top == "parcc":
                    theirs = layer(target)
                    if theirs > own:
                        found.append(Found(file, node.lineno, target, "upward",
                                           f"{module} (layer {own}) imports {target} (layer {theirs})"))
                if in_function and top not in LAZY_OK:
                    found.append(Found(file, node.lineno, target, "lazy",
                                       f"{module} imports {target} inside a function; move it to the top"))
                elif in_function and not comments & set(range(node.lineno - 1, (node.end_lineno or node.lineno) + 1)):
                    found.append(Found(file, node.lineno, target, "lazy",
                                       f"{module} imports {target} inside a function without a comment saying why"))
        inside = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
        for child in ast.iter_child_nodes(node):
            visit(child, inside)

    visit(tree, False)
    return found


def scan_package() -> list[Found]:
    found: list[Found] = []
    for path in sorted(PACKAGE.rglob("*.py")):
        found += scan(path.read_text(encoding="utf-8"), module_name(path), path.relative_to(SRC).as_posix(),
                      path.name == "__init__.py")
    return found


def test_every_module_has_a_layer() -> None:
    unknown = []
    for path in PACKAGE.rglob("*.py"):
        try:
            layer(module_name(path))
        except KeyError:
            unknown.append(module_name(path))
    assert not unknown, f"modules without a layer in tests/test_layers.py: {sorted(unknown)}"


def test_no_import_goes_up_a_layer_and_no_needless_lazy_import() -> None:
    found = scan_package()
    new = [f for f in found if f.key not in KNOWN]
    assert not new, "layer violations:\n" + "\n".join(map(str, new))
    gone = KNOWN - {f.key for f in found}
    assert not gone, f"fixed, so take them off KNOWN in tests/test_layers.py: {sorted(gone)}"


# -- the walker itself -----------------------------------------------------------


@pytest.mark.parametrize(
    ("source", "module", "problems"),
    [
        ("from .io.render import scene_svg\n", "parcc.scene", ["upward"]),
        ("def f():\n    from .io.render import scene_svg\n", "parcc.scene", ["upward", "lazy"]),
        ("from ..logic.ast import Spec\n", "parcc.plan.solve", []),
        ("from . import limits\n", "parcc.scene", []),
        ("from .. import __version__\n", "parcc.studio.app", ["upward"]),
        ("from ..plan import plan\n", "parcc.infer.conditional", []),
        ("def f():\n    import json\n", "parcc.scene", ["lazy"]),
        ("def f():\n    import scipy\n", "parcc.report.analysis", ["lazy"]),
        ("def f():\n    import scipy  # slow\n", "parcc.report.analysis", []),
        ("def f():\n    # slow, optional\n    from matplotlib import pyplot\n", "parcc.io.render", []),
        ("import parcc.studio.app\n", "parcc.io.render", ["upward"]),
        ("from ..cli import COMMANDS\n", "parcc.io.cli", []),
        ("from .io import notebook\n", "parcc", []),
    ],
)
def test_the_walker_finds_what_it_should(source: str, module: str, problems: list[str]) -> None:
    is_package = module == "parcc"
    assert sorted(f.problem for f in scan(source, module, "x.py", is_package)) == sorted(problems)
