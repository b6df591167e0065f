"""The byte link to the firmware: the :class:`Link` protocol and its TCP form, and the
processes behind it -- the x86 stand-in ``omrctl-fil-device`` or QEMU.

Every read has a timeout, so a firmware that stops answering gives a verdict, never a
hang.  A process this module starts is ended by :meth:`Device.close`.
"""

from __future__ import annotations

import contextlib
import socket
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

__all__ = ["Device", "Link", "LinkError", "TcpLink", "free_port", "qemu_argv", "start_device"]

QEMU_MACHINE = "netduinoplus2"
"""The board: STM32F405, the Cortex-M4F at 168 MHz (docs/firmware.md says why)."""


class LinkError(RuntimeError):
    """The firmware could not be reached (start, connect or reset failed)."""


class Link(Protocol):
    """Bytes to and from the firmware."""

    name: str

    def write(self, data: bytes) -> None: ...

    def read(self, timeout: float) -> bytes:
        """Bytes received within ``timeout`` seconds (empty if none)."""
        ...

    def reset(self) -> None:
        """Reset the firmware (a power-on reset)."""
        ...

    def close(self) -> None: ...


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _connect(port: int, deadline: float, proc: subprocess.Popen[bytes] | None) -> socket.socket:
    while True:
        try:
            sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return sock
        except OSError as exc:
            if proc is not None and proc.poll() is not None:
                raise LinkError(f"the device exited with status {proc.returncode} before accepting") from exc
            if time.monotonic() > deadline:
                raise LinkError(f"no connection to 127.0.0.1:{port}: {exc}") from exc
            time.sleep(0.05)


class Device:
    """A firmware process (stand-in or QEMU) and its UART socket, and optionally a QEMU
    monitor socket for ``system_reset``.  Without a monitor, a reset restarts the
    process (the stand-in keeps no state across processes, so that is a cold start)."""

    def __init__(
        self,
        argv: Sequence[str],
        uart_port: int,
        *,
        monitor_port: int | None = None,
        connect_timeout: float = 20.0,
        log: Path | None = None,
    ) -> None:
        self.argv = list(argv)
        self.uart_port = uart_port
        self.monitor_port = monitor_port
        self.connect_timeout = connect_timeout
        self._log = log
        self.proc: subprocess.Popen[bytes] | None = None
        self.sock: socket.socket | None = None
        self.monitor: socket.socket | None = None
        self.start()

    def start(self) -> None:
        out = self._log.open("ab") if self._log is not None else subprocess.DEVNULL
        try:
            self.proc = subprocess.Popen(self.argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        except OSError as exc:
            raise LinkError(f"cannot start {self.argv[0]}: {exc}") from exc
        deadline = time.monotonic() + self.connect_timeout
        self.sock = _connect(self.uart_port, deadline, self.proc)
        if self.monitor_port is not None:
            self.monitor = _connect(self.monitor_port, deadline, self.proc)

    def monitor_command(self, cmd: str) -> None:
        """Send one line to the QEMU monitor."""
        if self.monitor is None:
            raise LinkError("no QEMU monitor")
        self.monitor.sendall(cmd.encode() + b"\n")

    def close(self) -> None:
        for s in (self.sock, self.monitor):
            if s is not None:
                with contextlib.suppress(OSError):
                    s.close()
        self.sock = self.monitor = None
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5.0)
        self.proc = None


class TcpLink:
    """A :class:`Link` over the UART socket of a :class:`Device`."""

    def __init__(self, device: Device, name: str) -> None:
        self.device = device
        self.name = name

    def _sock(self) -> socket.socket:
        if self.device.sock is None:
            raise LinkError("the link is closed")
        return self.device.sock

    def write(self, data: bytes) -> None:
        try:
            self._sock().sendall(data)
        except OSError as exc:
            raise LinkError(f"write to the firmware failed: {exc}") from exc

    def read(self, timeout: float) -> bytes:
        sock = self._sock()
        sock.settimeout(max(timeout, 1e-6))
        try:
            data = sock.recv(4096)
        except TimeoutError:
            return b""
        except OSError as exc:
            raise LinkError(f"read from the firmware failed: {exc}") from exc
        if not data:
            raise LinkError("the firmware closed the link")
        return data

    def reset(self) -> None:
        if self.device.monitor is not None:
            self.device.monitor_command("system_reset")
            return
        self.device.close()
        self.device.start()

    def close(self) -> None:
        self.device.close()


def qemu_argv(elf: str, case: int, uart_port: int, monitor_port: int, qemu: str = "qemu-system-arm") -> list[str]:
    """The QEMU command line of the lockstep firmware ``elf``: USART1 on ``uart_port``
    (QEMU waits for the host, no Nagle), the monitor on ``monitor_port``, the case
    through semihosting."""
    return [
        qemu,
        "-M",
        QEMU_MACHINE,
        "-display",
        "none",
        "-serial",
        f"tcp:127.0.0.1:{uart_port},server=on,wait=on,nodelay=on",
        "-monitor",
        f"tcp:127.0.0.1:{monitor_port},server=on,wait=off",
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
        elf,
        "-append",
        f"case={case}",
    ]


def start_device(
    argv: Sequence[str], uart_port: int, *, monitor_port: int | None = None, name: str = "device"
) -> TcpLink:
    """Start ``argv`` (which listens on ``uart_port``) and connect a :class:`TcpLink`."""
    return TcpLink(Device(argv, uart_port, monitor_port=monitor_port), name)
