"""No module of the package is over 600 lines and no function over 80 (docstring included),
so each still reads in one sitting; the check reads the source with :mod:`ast`."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "omrctl"
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


def too_long(root: Path, max_module: int = MAX_MODULE_LINES, max_function: int = MAX_FUNCTION_LINES) -> list[str]:
    """Every module over ``max_module`` lines and every function over ``max_function``."""
    found = []
    for path in sorted(root.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(root.parent)
        lines = len(text.splitlines())
        if lines > max_module:
            found.append(f"{rel}: {lines} lines")
        for node in ast.walk(ast.parse(text, str(path))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                if length > max_function:
                    found.append(f"{rel}:{node.lineno} {node.name}: {length} lines")
    return found


def test_no_module_or_function_of_the_package_is_too_long() -> None:
    assert too_long(PACKAGE) == []


def test_the_check_sees_a_long_module_and_a_long_function(tmp_path: Path) -> None:
    pkg = tmp_path / "fake"
    pkg.mkdir()
    (pkg / "short.py").write_text("def f():\n    return 1\n")
    body = "".join(f"    x{i} = {i}\n" for i in range(80))
    (pkg / "long.py").write_text("def g():\n" + body + "\n" * 530)
    assert too_long(pkg) == ["fake/long.py: 611 lines", "fake/long.py:1 g: 81 lines"]
    assert too_long(pkg, max_module=611, max_function=81) == []
