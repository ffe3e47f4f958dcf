"""The package's shape, read from its source: no private name crosses a module, no class derives from another
module's private class, no ``getattr`` with a literal name stands in for a type, MuJoCo is stepped only where the
run, the identification probes and the bench's bare loop step it, and no module or function outgrows its limit."""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "tmc_mujoco"
MODULES = sorted(PACKAGE.rglob("*.py"))

MAX_MODULE_LINES = 500
MAX_FUNCTION_CODE_LINES = 80
#: ``getattr`` with a literal name on objects that are not the project's: a stream, a process pool's workers, an
#: optional package's version.
FOREIGN_GETATTR = {("progress.py", "isatty"), ("apps/sweep/scheduler.py", "_processes"),
                   ("apps/bench/rows.py", "__version__")}
#: The modules that step MuJoCo: the run's stepping, the tick-map probes, the bench's bare loop.
STEPPERS = {"sim/stepping.py", "sim/plant.py", "sim/bare.py"}


def _rel(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_the_scan_sees_the_package():
    assert len(MODULES) > 100 and PACKAGE / "sim" / "run.py" in MODULES


def test_no_module_imports_a_private_name_of_another():
    found = []
    for p in MODULES:
        for node in ast.walk(_tree(p)):
            if not isinstance(node, ast.ImportFrom) or node.module == "__future__":
                continue
            for alias in node.names:
                if not _private(alias.name):
                    continue
                found.append(f"{_rel(p)}:{node.lineno}: from {'.' * node.level}{node.module or ''} import "
                             f"{alias.name}")
    assert found == []


def test_no_class_derives_from_another_modules_private_class():
    found = []
    for p in MODULES:
        tree = _tree(p)
        own = {node.name for node in ast.walk(tree) if isinstance(node, ast.ClassDef)}
        for node in ast.walk(tree):
            if not isinstance(node, ast.ClassDef):
                continue
            for base in node.bases:
                name = base.attr if isinstance(base, ast.Attribute) else getattr(base, "id", "")
                if _private(name) and (isinstance(base, ast.Attribute) or name not in own):
                    found.append(f"{_rel(p)}:{node.lineno}: class {node.name}({ast.unparse(base)})")
    assert found == []


def test_no_getattr_with_a_literal_name_on_the_projects_objects():
    found = []
    for p in MODULES:
        for node in ast.walk(_tree(p)):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in {"getattr", "hasattr"} and len(node.args) >= 2
                    and isinstance(node.args[1], ast.Constant)
                    and (_rel(p), node.args[1].value) not in FOREIGN_GETATTR):
                found.append(f"{_rel(p)}:{node.lineno}: {ast.unparse(node)}")
    assert found == []


def test_mujoco_is_stepped_only_by_the_run_the_probes_and_the_bare_loop():
    stepping = {"mj_step", "rollout"}
    found = set()
    for p in MODULES:
        for node in ast.walk(_tree(p)):
            if isinstance(node, ast.Attribute) and node.attr in stepping and isinstance(node.ctx, ast.Load):
                found.add(_rel(p))
            if isinstance(node, ast.ImportFrom) and any(a.name in stepping for a in node.names):
                found.add(_rel(p))
    assert found == STEPPERS


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_module_size(path):
    assert len(path.read_text().splitlines()) <= MAX_MODULE_LINES


def _code_lines(source: str) -> set[int]:
    """Line numbers that hold code: not blank, not only a comment, not a docstring."""
    lines = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                            tokenize.ENDMARKER}:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)  # an ast node's field, not a project object
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            docstrings.update(range(body[0].lineno, body[0].end_lineno + 1))
    return lines - docstrings


def test_code_lines_count_code_only():
    src = 'def f(x):\n    """Doc.\n\n    More."""\n    # why\n\n    y = (x +\n         1)\n    return y\n'
    assert _code_lines(src) == {1, 7, 8, 9}


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_function_size(path):
    source = path.read_text()
    code = _code_lines(source)
    long = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = len(code & set(range(node.lineno, node.end_lineno + 1)))
            if n > MAX_FUNCTION_CODE_LINES:
                long.append(f"{node.name}: {n} lines of code")
    assert long == []
