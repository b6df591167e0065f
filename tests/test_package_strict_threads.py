"""The threading contract: a controller or a bank is used by one thread at a time. A call
that overlaps another on the same object raises `omrctl.ConcurrentUseError` (a
`RuntimeError`) and changes nothing; calls on different objects run in parallel."""

from __future__ import annotations

import threading

import numpy as np

import omrctl

N = 20_000


def bank_args(t: float) -> list[object]:
    x = np.zeros((N, 3))
    x[:, 0] = 0.1
    return [t, x, np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3))]


def test_the_error_type_is_exported_and_a_runtime_error() -> None:
    assert issubclass(omrctl.ConcurrentUseError, RuntimeError)
    assert "ConcurrentUseError" in omrctl.__all__
    assert omrctl.ConcurrentUseError.__doc__ and "thread" in omrctl.ConcurrentUseError.__doc__


def test_a_bank_stepped_from_two_threads_raises_concurrent_use_error() -> None:
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=N)
    bank.step(*bank_args(0.0))
    started, done = threading.Event(), threading.Event()
    errors: list[BaseException] = []

    def stepper() -> None:
        started.set()
        for k in range(1, 200):
            if done.is_set():
                return
            try:
                bank.step(*bank_args(k * 1e-3))
            except omrctl.ConcurrentUseError as exc:  # the overlap, seen from this side
                errors.append(exc)
                return

    th = threading.Thread(target=stepper)
    th.start()
    started.wait()
    seen = None
    try:
        for _ in range(100_000):
            try:
                bank.snapshot(0)
                bank.step_into(0.0, np.zeros((N, 5, 3)), np.zeros((N, omrctl.Output.SIZE)))
            except omrctl.ConcurrentUseError as exc:
                seen = exc
                break
            except omrctl.StepError as exc:  # t did not increase: the call ran alone
                errors.append(exc)
            if not th.is_alive():
                break
    finally:
        done.set()
        th.join()
    # Whichever call came second saw the overlap (either thread can be the one).
    seen = seen or next((e for e in errors if isinstance(e, omrctl.ConcurrentUseError)), None)
    assert seen is not None, "no overlapping call was seen"
    assert "thread" in str(seen) and "ControllerBank" in str(seen)


def test_banks_in_different_threads_do_not_interfere() -> None:
    # The ablation: one bank per thread never raises.
    banks = [omrctl.ControllerBank(omrctl.Params.paper(1), n=2000) for _ in range(2)]
    failures: list[BaseException] = []

    def run(b: omrctl.ControllerBank) -> None:
        try:
            for k in range(30):
                x = np.full((2000, 3), 0.1)
                z = np.zeros((2000, 3))
                b.step(k * 1e-3, x, z, z, z, z)
        except BaseException as exc:
            failures.append(exc)

    threads = [threading.Thread(target=run, args=(b,)) for b in banks]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not failures
    assert [b.snapshot(0).steps for b in banks] == [30, 30]
