"""One schema: every parameter and output field the core declares (its tables
`for_each_param!` and `for_each_output!`) reaches Python, the stubs and the C header."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import omrctl

ROOT = Path(__file__).resolve().parents[1]
STUB = ROOT / "python" / "omrctl" / "_omrctl.pyi"
HEADER = ROOT / "include" / "omrctl.h"


def _stub_class(name: str) -> ast.ClassDef:
    tree = ast.parse(STUB.read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return node
    raise AssertionError(f"class {name} not in {STUB}")


def _properties(cls: ast.ClassDef) -> list[str]:
    return [
        n.name
        for n in cls.body
        if isinstance(n, ast.FunctionDef)
        and any(isinstance(d, ast.Name) and d.id == "property" for d in n.decorator_list)
    ]


def test_generated_stub_blocks_are_up_to_date() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "gen-stubs"), "--check"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr


def test_every_parameter_is_in_python_and_the_stubs() -> None:
    names = [n for n, _, _ in omrctl.Params.schema()]
    assert list(omrctl.Params.FIELDS) == names
    p = omrctl.Params.paper(1)
    assert list(p.to_dict()) == names
    for n in names:
        getattr(p, n)  # a getter for every field
        assert omrctl.Params.describe(n)
    stub = _stub_class("Params")
    assert _properties(stub) == names
    replace = next(f for f in stub.body if isinstance(f, ast.FunctionDef) and f.name == "replace")
    assert [a.arg for a in replace.args.kwonlyargs] == names


def test_every_output_is_in_python_and_the_stubs() -> None:
    names = [n for n, _, _ in omrctl.Output.schema()]
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    out = ctrl.step(0.0, [0.1, 0.1, 0.1], [0, 0, 0], [0.5, 0, 0], [0, 0.2, 0], [-0.08, 0, 0])
    assert list(out.to_dict()) == names
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    z = [[0.0, 0.0, 0.0]] * 2
    bout = bank.step(0.0, [[0.1, 0.1, 0.1]] * 2, z, [[0.5, 0, 0]] * 2, [[0, 0.2, 0]] * 2, [[-0.08, 0, 0]] * 2)
    assert list(bout.to_dict()) == names + ["ok", "error"]
    assert _properties(_stub_class("Output")) == names
    assert _properties(_stub_class("BankOutput")) == names + ["ok", "error"]


def _c_struct_fields(struct: str) -> list[str]:
    """The field names of `typedef struct { ... } struct;` in the header (cbindgen's form)."""
    text = HEADER.read_text()
    end = text.find("} " + struct + ";")
    assert end >= 0, f"struct {struct} not in {HEADER}"
    start = text.rfind("typedef struct {", 0, end)
    body = re.sub(r"/\*.*?\*/", "", text[start + len("typedef struct {") : end], flags=re.S)
    return re.findall(r"\b(\w+)(?:\[[^\]]*\])?;", body)


def test_every_parameter_and_output_is_in_the_c_header() -> None:
    params = _c_struct_fields("omrctl_params")
    for n, _, _ in omrctl.Params.schema():
        assert n in params, f"omrctl_params lacks {n}"
    outputs = _c_struct_fields("omrctl_output")
    for n, _, _ in omrctl.Output.schema():
        # `switch` is a C keyword: the C field is `switch_`.
        assert (n + "_" if n == "switch" else n) in outputs, f"omrctl_output lacks {n}"
