"""omrctl.studies.fil.link: the TCP link to a firmware process, against a small echo server
in a Python process standing in for the device (no QEMU needed), and QEMU's command line."""

from __future__ import annotations

import sys
import time

import pytest

from omrctl.studies.fil.link import QEMU_MACHINE, LinkError, free_port, qemu_argv, start_device

ECHO = (
    "import socket, sys\n"
    "s = socket.socket(); s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)\n"
    "s.bind(('127.0.0.1', int(sys.argv[1]))); s.listen(1)\n"
    "c, _ = s.accept()\n"
    "while (d := c.recv(4096)):\n"
    "    c.sendall(d.upper())\n"
)


def _read(link: object, n: int) -> bytes:
    out = b""
    deadline = time.monotonic() + 10.0
    while len(out) < n and time.monotonic() < deadline:
        out += link.read(0.5)  # type: ignore[attr-defined]
    return out


def test_bytes_go_both_ways_a_reset_restarts_the_process_and_close_ends_it() -> None:
    port = free_port()
    link = start_device([sys.executable, "-c", ECHO, str(port)], port, name="echo")
    try:
        assert link.name == "echo"
        link.write(b"tick")
        assert _read(link, 4) == b"TICK"
        assert link.read(0.05) == b""  # nothing more within the timeout
        first = link.device.proc
        assert first is not None
        link.reset()  # no monitor: the process is restarted (a cold start)
        assert first.poll() is not None and link.device.proc is not first
        link.write(b"again")
        assert _read(link, 5) == b"AGAIN"
        proc = link.device.proc
    finally:
        link.close()
    assert proc is not None and proc.poll() is not None  # terminated
    with pytest.raises(LinkError, match="the link is closed"):
        link.read(0.01)
    with pytest.raises(LinkError, match="no QEMU monitor"):
        link.device.monitor_command("system_reset")


def test_a_device_that_exits_or_cannot_start_is_a_link_error() -> None:
    port = free_port()
    with pytest.raises(LinkError, match="the device exited with status 3 before accepting"):
        start_device([sys.executable, "-c", "raise SystemExit(3)"], port)
    with pytest.raises(LinkError, match="cannot start /nonexistent/firmware"):
        start_device(["/nonexistent/firmware"], port)


def test_a_device_that_closes_the_link_is_a_link_error() -> None:
    port = free_port()
    once = ECHO.replace("while (d := c.recv(4096)):\n    c.sendall(d.upper())\n", "c.close()\n")
    link = start_device([sys.executable, "-c", once, str(port)], port)
    try:
        with pytest.raises(LinkError, match="the firmware closed the link"):
            _read(link, 1)
    finally:
        link.close()


def test_qemu_runs_the_lockstep_elf_on_the_board_with_the_case_by_semihosting() -> None:
    argv = qemu_argv("fw.elf", 2, 4100, 4101, qemu="/opt/qemu")
    assert argv[0] == "/opt/qemu" and argv[argv.index("-M") + 1] == QEMU_MACHINE == "netduinoplus2"
    assert argv[argv.index("-serial") + 1] == "tcp:127.0.0.1:4100,server=on,wait=on,nodelay=on"
    assert argv[argv.index("-monitor") + 1] == "tcp:127.0.0.1:4101,server=on,wait=off"
    assert argv[argv.index("-kernel") + 1] == "fw.elf" and argv[argv.index("-append") + 1] == "case=2"
