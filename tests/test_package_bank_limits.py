"""No Rust panic or allocation abort crosses into Python: the bank's size limits, run in a
child process (an abort would kill the test runner), and a scan of the bindings' source
for the constructs that panic."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "crates" / "omrctl-py" / "src"

CHILD = textwrap.dedent(
    """
    import resource, sys
    # A cap on the address space makes allocation failure certain and harmless here.
    cap = 2 * 1024**3
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    import omrctl
    p = omrctl.Params.paper(1)
    n = int(sys.argv[1])
    dtype = sys.argv[2]
    try:
        omrctl.ControllerBank(p, n=n, dtype=dtype)
    except Exception as exc:  # a PanicException is a BaseException: it would escape
        print(type(exc).__name__ + ": " + str(exc))
        sys.exit(0)
    print("built")
    """
)


def run_child(n: int, dtype: str = "float64") -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", CHILD, str(n), dtype], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("n", [2**62, 2**63 - 1, 10**9, 10**7, 2**64, 2**100, -1])
def test_an_impossible_bank_size_is_an_error_not_a_crash(n: int, dtype: str) -> None:
    r = run_child(n, dtype)
    assert r.returncode == 0, f"child died with {r.returncode}: {r.stderr[-2000:]}"
    line = r.stdout.strip()
    assert line.startswith(("MemoryError: ", "ValueError: ")), line
    assert "`n`" in line or "memory" in line.lower(), line
    assert "panicked" not in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_possible_bank_size_is_built_under_the_same_cap() -> None:
    # The ablation of the test above: the cap itself does not make every bank fail.
    r = run_child(1000)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "built"


def rust_sources() -> dict[Path, str]:
    files = {p: p.read_text(encoding="utf-8") for p in sorted(SRC.glob("*.rs"))}
    assert len(files) >= 8
    return files


def code_only(text: str) -> str:
    """The source without comments, string literals and `#[cfg(test)]` modules."""
    text = re.sub(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{.*", "", text, flags=re.S)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    return re.sub(r"//[^\n]*", "", text)


PANICKING = {
    "unwrap()": r"\.unwrap\(\)",
    "expect()": r"\.expect\(",
    "unwrap_err()": r"\.unwrap_err\(\)",
    "panic!": r"\bpanic!",
    "unreachable!": r"\bunreachable!",
    "todo!": r"\btodo!",
    "unimplemented!": r"\bunimplemented!",
    "assert!": r"\bassert(_eq|_ne)?!",
    "a vec![x; n] of a run-time length": r"vec!\[[^\]]*;\s*[A-Za-z_]",
    "with_capacity of a run-time length": r"with_capacity\(\s*[A-Za-z_]",
    "ndarray's from_shape_fn (an infallible allocation)": r"from_shape_fn",
}


@pytest.mark.parametrize("what", sorted(PANICKING))
def test_the_bindings_have_no_panicking_construct(what: str) -> None:
    pattern = re.compile(PANICKING[what])
    hits = [
        f"{path.name}:{code[: m.start()].count(chr(10)) + 1}"
        for path, text in rust_sources().items()
        for code in [code_only(text)]
        for m in pattern.finditer(code)
    ]
    assert not hits, f"{what} in {', '.join(hits)}"


def test_the_scan_sees_a_panicking_construct() -> None:
    # The scan's ablation: it finds each construct in code, not in a comment or a string.
    sample = 'fn f(n: usize) { let v = vec![0u8; n]; v.get(0).unwrap(); } // x.unwrap()\n"a.unwrap()"'
    code = code_only(sample)
    assert re.search(PANICKING["unwrap()"], code) and re.search(PANICKING["a vec![x; n] of a run-time length"], code)
    assert code.count("unwrap") == 1


def test_the_bindings_deny_the_panicking_lints() -> None:
    # Slice indexing and the rest are refused by clippy (run with -D warnings), crate-wide,
    # with no local exemption.
    lib = (SRC / "lib.rs").read_text(encoding="utf-8")
    for lint in ("unwrap_used", "expect_used", "panic", "indexing_slicing", "unreachable"):
        assert re.search(rf"#!\[deny\([^\]]*clippy::{lint}\b", lib), lint
    for path, text in rust_sources().items():
        assert not re.search(r"allow\([^)]*clippy::(unwrap_used|expect_used|panic|indexing_slicing)", text), path
