"""The tests mirror the package: every module python/omrctl/<path>/<name>.py has its tests in
tests/<path>/test_<name>.py (docs/ARCHITECTURE.md, "Tests mirror the layers"). A module with
no file there fails this test unless it is listed below with the reason."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "omrctl"
TESTS = ROOT / "tests"

# Modules whose tests live elsewhere on purpose, each with where and why.
TESTED_ELSEWHERE = {
    # `python -m omrctl` is app.cli's main; tests/app/test_cli_strict_files.py runs it.
    "__main__.py",
    # the pre-layer import paths, a shim; tests/loop/test_engine.py imports one and sees the warning.
    "_deprecated.py",
    # type aliases only, no behaviour: mypy --strict over the package is its check.
    "core/_typing.py",
}


def mirrored_test(module: Path, package: Path, tests: Path) -> Path:
    """The test file of `module` (a path under `package`): same folders, `test_` prefix."""
    rel = module.relative_to(package)
    return tests / rel.parent / f"test_{rel.name}"


def unmirrored(package: Path, tests: Path, allowed: set[str]) -> list[str]:
    """Modules of `package` (package `__init__.py` files aside: they re-export) with no test
    file at their mirrored path under `tests` and not in `allowed`."""
    missing = []
    for module in sorted(package.rglob("*.py")):
        rel = module.relative_to(package).as_posix()
        if module.name == "__init__.py" or rel in allowed:
            continue
        if not mirrored_test(module, package, tests).is_file():
            missing.append(rel)
    return missing


def test_every_module_has_its_test_file_at_the_mirrored_path() -> None:
    missing = unmirrored(PACKAGE, TESTS, TESTED_ELSEWHERE)
    assert missing == [], f"modules without tests/<path>/test_<name>.py: {missing}"


def test_the_exceptions_name_existing_modules_without_a_mirrored_file() -> None:
    modules = {m.relative_to(PACKAGE).as_posix() for m in PACKAGE.rglob("*.py")}
    assert TESTED_ELSEWHERE <= modules
    mirrored = sorted(m for m in TESTED_ELSEWHERE if mirrored_test(PACKAGE / m, PACKAGE, TESTS).is_file())
    assert mirrored == [], f"these have their mirrored test file now, take them off TESTED_ELSEWHERE: {mirrored}"


def test_the_check_sees_a_module_without_its_test_file(tmp_path: Path) -> None:
    package, tests = tmp_path / "pkg", tmp_path / "tests"
    for rel in ("__init__.py", "a.py", "sub/__init__.py", "sub/b.py", "sub/c.py", "d.py"):
        (package / rel).parent.mkdir(parents=True, exist_ok=True)
        (package / rel).write_text("")
    for rel in ("test_a.py", "sub/test_b.py", "test_c.py"):  # c's test is not at its mirrored path
        (tests / rel).parent.mkdir(parents=True, exist_ok=True)
        (tests / rel).write_text("")
    assert unmirrored(package, tests, set()) == ["d.py", "sub/c.py"]
    assert unmirrored(package, tests, {"d.py"}) == ["sub/c.py"]
    (tests / "sub" / "test_c.py").write_text("")
    assert unmirrored(package, tests, {"d.py"}) == []
