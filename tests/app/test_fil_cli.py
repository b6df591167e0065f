"""Firmware in the loop end to end: short runs (a few seconds of robot time) of the real
firmware loop -- the x86 stand-in ``omrctl-fil-device`` and the Cortex-M4F firmware on
``qemu-system-arm -M netduinoplus2`` -- closed through MuJoCo, with the replay tool
checking bit identity.

The binaries are found through OMRCTL_FIL_DEVICE, OMRCTL_FIL_REPLAY and
OMRCTL_FIL_FIRMWARE (the lockstep ELF), else at the firmware build's paths.  Missing
ones skip with the reason, except under OMRCTL_REQUIRE_SYSTEM_DEPS=1 (scripts/test),
where they fail."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

import omrctl.world.mujoco  # noqa: F401  (first: picks MUJOCO_GL=egl on a headless machine)

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

from omrctl.app.fil_cli import main
from omrctl.studies.fil.codec import ActuatorFrame, FrameReader, encode
from omrctl.studies.fil.wire import Record, read_wire

pytestmark = pytest.mark.firmware

ROOT = Path(__file__).resolve().parents[2]
HOST_BIN = ROOT / "firmware" / "target" / "host"


def _require(missing: str | None) -> None:
    """Skip with the reason, or fail under OMRCTL_REQUIRE_SYSTEM_DEPS=1."""
    if missing is None:
        return
    if os.environ.get("OMRCTL_REQUIRE_SYSTEM_DEPS") == "1":
        pytest.fail(missing)
    pytest.skip(missing)


def _binary(env: str, name: str) -> str:
    path = os.environ.get(env) or str(HOST_BIN / name)
    _require(
        None
        if Path(path).is_file() and os.access(path, os.X_OK)
        else f"{name} not found at {path} (build: cd firmware && cargo build --profile host -p omrctl-fil-host; "
        f"or set {env})"
    )
    return path


@pytest.fixture(scope="module")
def standin() -> list[str]:
    return ["--target", "device", "--device-bin", _binary("OMRCTL_FIL_DEVICE", "omrctl-fil-device")]


@pytest.fixture(scope="module")
def replay() -> list[str]:
    return ["--replay-tool", _binary("OMRCTL_FIL_REPLAY", "omrctl-fil-replay")]


def _run(tmp: Path, target: list[str], replay: list[str], *extra: str) -> tuple[int, dict[str, object]]:
    argv = [*target, *replay, "--out", str(tmp), "--no-progress", "--no-figures", *extra]
    status = main(argv)
    return status, json.loads((tmp / "metrics.json").read_text())


@pytest.mark.parametrize("case", [1, 2])
def test_the_standin_holds_the_funnel_and_replays_bit_identically(
    tmp_path: Path, standin: list[str], replay: list[str], case: int
) -> None:
    status, doc = _run(tmp_path, standin, replay, "--case", str(case), "--duration", "3")
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert status == 0 and v["passed"] and v["funnel_held"] and v["replay_identical"] is True
    assert doc["periods"] == 3001 and doc["hellos"] == [{"period": 0, "boot": 0, "version": 2, "impl": 0, "case": case}]
    # the firmware's own bytes as golden vectors: the host's codec re-encodes every frame
    # it wrote to the same bytes, and it echoed every SENSOR frame the host wrote
    back = b"".join(d for kind, d in read_wire(tmp_path / "wire.bin") if kind is Record.FROM_FIRMWARE)
    frames = FrameReader().feed(back)
    assert len(frames) == 3002 and all(encode(f) == raw for f, raw in frames)
    echoes = [f.seq_echo for f, _ in frames if isinstance(f, ActuatorFrame)]
    assert echoes == list(range(3001))


def test_the_standin_survives_every_fault_with_its_watchdog(
    tmp_path: Path, standin: list[str], replay: list[str]
) -> None:
    faults = ["--drop", "0.01", "--corrupt", "0.01", "--stall", "1.0:0.2", "--reset", "2.0:warm", "--reset", "2.6:cold"]
    _, doc = _run(tmp_path, standin, replay, "--duration", "3.5", *faults)
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert v["watchdog_ok"] and v["watchdog_gaps_checked"] >= 1 and v["wire_ok"] and v["firmware_alive"]
    assert v["replay_identical"] is True
    assert [h["boot"] for h in doc["hellos"]] == [0, 1, 0]  # type: ignore[index, union-attr]
    (stall,) = doc["stalls"]  # type: ignore[misc]
    assert stall["zero_after_last_valid_ms"] <= 50.0  # type: ignore[index]


def test_ablation_the_standin_without_watchdog_fails_the_stall_verdict(
    tmp_path: Path, standin: list[str], replay: list[str]
) -> None:
    status, doc = _run(tmp_path, standin, replay, "--duration", "2", "--stall", "1.0:0.2", "--no-watchdog")
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert status == 1 and not v["watchdog_ok"] and v["firmware_alive"] and v["replay_identical"] is True


FW_ELF = ROOT / "firmware" / "target" / "thumbv7em-none-eabihf" / "release" / "omrctl-fil-fw"


@pytest.fixture(scope="module")
def qemu() -> list[str]:
    return _rust_firmware()


def _rust_firmware() -> list[str]:
    _require(None if shutil.which("qemu-system-arm") else "qemu-system-arm is not installed")
    elf = os.environ.get("OMRCTL_FIL_FIRMWARE") or str(FW_ELF)
    _require(
        None
        if Path(elf).is_file()
        else f"the lockstep firmware is not built at {elf} (cd firmware && cargo build --release -p omrctl-fil-fw "
        "--target thumbv7em-none-eabihf -Zbuild-std=core; or set OMRCTL_FIL_FIRMWARE)"
    )
    return ["--target", "qemu", "--firmware", elf, "--timeout", "20"]


def test_qemu_firmware_holds_the_funnel_and_replays_bit_identically(
    tmp_path: Path, qemu: list[str], replay: list[str]
) -> None:
    """One second of robot time on the emulated Cortex-M4F (QEMU moves about one byte
    per main-loop turn: a few ms of wall time per period, docs/fil.md)."""
    status, doc = _run(tmp_path, qemu, replay, "--case", "1", "--duration", "1")
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert status == 0 and v["passed"] and v["replay_identical"] is True and doc["periods"] == 1001


def test_qemu_firmware_survives_a_stall_and_warm_and_cold_resets(
    tmp_path: Path, qemu: list[str], replay: list[str]
) -> None:
    faults = ["--corrupt", "0.02", "--stall", "0.3:0.1", "--reset", "0.6:warm", "--reset", "0.9:cold"]
    _, doc = _run(tmp_path, qemu, replay, "--case", "2", "--duration", "1.2", *faults)
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert v["watchdog_ok"] and v["watchdog_gaps_checked"] == 1 and v["wire_ok"] and v["firmware_alive"]
    assert v["replay_identical"] is True
    assert [(h["boot"], h["case"]) for h in doc["hellos"]] == [(0, 2), (1, 2), (0, 2)]  # type: ignore[index, union-attr]


C_ELF_DIR = ROOT / "firmware" / "target" / "fil-c"


def _c_firmware(case: int) -> list[str]:
    """The LOCKSTEP build of the loop written in C (firmware/fil-c), one per case: it
    embeds its case's preset (scripts/fil-check builds both)."""
    _require(None if shutil.which("qemu-system-arm") else "qemu-system-arm is not installed")
    elf = C_ELF_DIR / f"omrctl-fil-c-case{case}.elf"
    _require(None if elf.is_file() else f"the C lockstep firmware is not built at {elf} (scripts/fil-check builds it)")
    return ["--target", "qemu", "--firmware", str(elf), "--timeout", "20"]


@pytest.mark.parametrize("case", [1, 2])
def test_the_c_firmware_on_qemu_holds_the_funnel_and_replays_bit_identically(
    tmp_path: Path, replay: list[str], case: int
) -> None:
    """The C loop through include/omrctl.h on the same board and link: its HELLO says C,
    and the Rust replay regenerates every byte it wrote."""
    status, doc = _run(tmp_path, _c_firmware(case), replay, "--case", str(case), "--duration", "1")
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert status == 0 and v["passed"] and v["replay_identical"] is True and doc["periods"] == 1001
    assert doc["firmware_impl"] == "C"
    assert doc["hellos"] == [{"period": 0, "boot": 0, "version": 2, "impl": 1, "case": case}]


@pytest.mark.slow
@pytest.mark.parametrize("impl", ["rust", "c"])
@pytest.mark.parametrize("case", [1, 2])
def test_the_full_20_s_run_on_qemu(tmp_path: Path, replay: list[str], case: int, impl: str) -> None:
    """The target run: 20 s at 1 kHz on the emulated board, the Rust loop and the C one,
    the funnel held and every frame bit-identical in the replay (about a minute of wall
    time each, more under load)."""
    target = _c_firmware(case) if impl == "c" else _rust_firmware()
    status, doc = _run(tmp_path, target, replay, "--case", str(case), "--duration", "20")
    v = doc["verdict"]
    assert isinstance(v, dict)
    assert status == 0 and v["passed"] and v["funnel_held"] and v["replay_identical"] is True
    assert doc["periods"] == 20_001 and doc["firmware_impl"] == {"rust": "Rust", "c": "C"}[impl]
