"""omrctl.app.evaluate_cli: the arguments of ``omrctl evaluate`` (its groups, its report
path) and their errors, with the evaluation itself stubbed where it would run."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from omrctl.app.cli import _parser, main
from omrctl.studies.eval.spec import GROUPS


def test_evaluate_only_refuses_an_unknown_group(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--quick", "--only", "sensing,traktion", "--no-progress"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"--only: unknown group 'traktion' (known: {', '.join(GROUPS)})" in err


def test_the_only_help_lists_every_group() -> None:
    """The help of --only names the groups of the suite, all of them, in their order."""
    sub = next(a for a in _parser()._actions if a.dest == "command")
    evaluate = sub.choices["evaluate"]  # type: ignore[attr-defined]
    text = next(a.help for a in evaluate._actions if a.dest == "only")
    assert f"({', '.join(GROUPS)})" in " ".join(text.split())


@pytest.mark.parametrize("kind", ["existing folder", "trailing slash", "file"])
def test_evaluate_out_takes_a_folder_or_a_file(kind: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``--out DIR`` (an existing folder, or any path ending in a slash) writes DIR/EVALUATION.md;
    any other path is the report's own file name."""
    import omrctl.studies.eval as ev

    written: list[str] = []

    done = SimpleNamespace(results=[], wall_time=0.0, workers=1)
    monkeypatch.setattr(ev, "evaluate", lambda *a, **k: done)
    monkeypatch.setattr(ev, "write_report", lambda e, out, dpi: written.append(str(out)) or [out])
    arg = {"existing folder": str(tmp_path), "trailing slash": f"{tmp_path}/new/", "file": f"{tmp_path}/r.md"}[kind]
    assert main(["evaluate", "--quick", "--out", arg, "--no-progress"]) == 0
    want = {"existing folder": tmp_path / "EVALUATION.md", "trailing slash": tmp_path / "new" / "EVALUATION.md"}
    assert written == [str(want.get(kind, tmp_path / "r.md"))]
