"""The package stays readable in pieces: no module over 600 lines and no function over 60
(its decorators and docstring counted), but for the numba kernels, whose loops are written
out for the compiler (``jit.Kernel(...)``)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "wigwag"
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 60


def _kernels(tree: ast.Module) -> set[str]:
    """The functions a module hands to ``jit.Kernel``: compiled loops, exempt."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and ast.unparse(node.func).endswith("Kernel") and node.args:
            first = node.args[0]
            if isinstance(first, ast.Name):
                names.add(first.id)
    return names


def long_functions(path: Path) -> list[str]:
    """``name (lines)`` for each function of ``path`` over the limit."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    kernels = _kernels(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name not in kernels:
            start = min([decorator.lineno for decorator in node.decorator_list] + [node.lineno])
            length = (node.end_lineno or node.lineno) - start + 1
            if length > MAX_FUNCTION_LINES:
                found.append(f"{node.name} ({length})")
    return found


def test_no_module_is_over_600_lines() -> None:
    big = {
        str(path.relative_to(SRC)): lines
        for path in sorted(SRC.rglob("*.py"))
        if (lines := path.read_text(encoding="utf-8").count("\n")) > MAX_MODULE_LINES
    }
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"


def test_no_function_is_over_60_lines_but_the_compiled_kernels() -> None:
    long = {
        str(path.relative_to(SRC)): found
        for path in sorted(SRC.rglob("*.py"))
        if (found := long_functions(path))
    }
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_the_size_check_counts_decorators_and_docstrings_and_spares_kernels(tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(58))
    module = tmp_path / "m.py"
    module.write_text(
        f'@decorated\ndef long():\n    """Doc."""\n{body}\n\n\ndef loops():\n{body}\n{body}\n\n\n'
        "KERNEL = jit.Kernel(loops)\n"
    )
    assert long_functions(module) == ["long (61)"]
