"""The closed loop's hook contract (omrctl.loop.engine's docstring): a hook cannot replace
the plant or a controller, the loop keeps the objects it started with, on_step returns
None, the order of the callbacks, when the checks after the advance stop a run and when
they do not, and the faults' install step that wraps before the run."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import omrctl
from omrctl.loop import Block, Loop, Recorder, run
from omrctl.studies import faults
from omrctl.world.plant import Plant, PlantBank
from omrctl.world.references import Circle

XI0 = (0.1, 0.1, 0.1)
FIELDS = ("t", "xi", "xi_dot", "u", "u_plant", "rho", "saturated", "alive")


def _run(on_step: Any = None, plant: Any = None, ctrl: Any = None, **kw: Any) -> tuple[Loop, dict[str, Any]]:
    rec = Recorder(FIELDS)
    loop = run(ctrl if ctrl is not None else omrctl.Controller(omrctl.Params.paper(1)),
               plant if plant is not None else Plant(), Circle(), rate_hz=1000.0,
               duration=kw.pop("duration", 0.05), xi0=XI0, on_step=on_step, observers=[rec], **kw)  # fmt: skip
    return loop, rec.arrays()


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return a.keys() == b.keys() and all(np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes() for k in a)


@pytest.mark.parametrize("name", ["plant", "controller", "blocks"])
def test_a_hook_that_replaces_the_plant_or_a_controller_is_refused(name: str) -> None:
    def swap(k: int, t: float, loop: Loop) -> None:
        if k == 3:
            new: Any = {"plant": Plant(), "controller": omrctl.Controller(omrctl.Params.paper(2))}.get(name, ())
            setattr(loop, name, new)

    with pytest.raises(AttributeError, match=f"Loop.{name} cannot be replaced during a run"):
        _run(swap)


def test_a_hook_may_change_the_plant_state_through_its_methods() -> None:
    """The other side: ``reset`` on loop.plant is allowed and is what sample 3 reads."""
    moved = (0.3, -0.2, 0.05)

    def push(k: int, t: float, loop: Loop) -> None:
        if k == 3:
            loop.plant.reset(moved, (0.0, 0.0, 0.0), t)

    _, a = _run(push)
    _, nominal = _run()
    np.testing.assert_array_equal(a["xi"][3, 0], moved)
    assert not np.array_equal(a["xi"][3, 0], nominal["xi"][3, 0])
    np.testing.assert_array_equal(a["xi"][:3], nominal["xi"][:3])


def test_the_loop_keeps_the_plant_and_controller_it_started_with() -> None:
    """A hook that goes around the read-only attributes changes nothing: the run drives
    the objects it started with (bit for bit the run without the hook)."""
    other_plant, other_ctrl = Plant(), omrctl.Controller(omrctl.Params.paper(2))

    def sneak(k: int, t: float, loop: Loop) -> None:
        if k == 2:
            loop._plant = other_plant
            loop._blocks = ((other_ctrl, slice(0, 1)),)

    _, a = _run(sneak)
    _, nominal = _run()
    assert _same(a, nominal)
    assert other_plant.t == 0.0 and other_ctrl.snapshot() == omrctl.Controller(omrctl.Params.paper(2)).snapshot()


def test_on_step_returns_none_and_anything_else_is_an_error() -> None:
    loop, _ = _run(lambda k, t, loop: None)
    assert loop.completed and loop.samples == 51
    with pytest.raises(TypeError, match="on_step returned bool, not None: a hook cannot stop the run"):
        _run(lambda k, t, loop: k == 4)


class _Logged:
    """A plant (delegating to ``inner``) that logs its advances into ``log``."""

    def __init__(self, inner: Any, log: list[tuple[str, int]]) -> None:
        self.inner, self.log = inner, log

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def advance(self, u: Any, dt: float) -> None:
        self.log.append(("advance", round(self.inner.t * 1000)))
        self.inner.advance(u, dt)


def test_the_callbacks_run_in_the_documented_order() -> None:
    """n = 3 at 1 kHz, blocks of 2 samples: per sample on_step, sensor, actuator; the
    observer when a block is full (before the advance) and at the end; no advance after
    the last sample."""
    log: list[tuple[str, int]] = []

    class Obs:
        outputs = ("u",)

        def update(self, block: Block, loop: Loop) -> None:
            log.append(("update", block.k0))

    def sensor(t: float, plant: Any) -> Any:
        log.append(("sensor", round(t * 1000)))
        return plant.xi, plant.xi_dot

    def actuator(t: float, u: Any) -> Any:
        log.append(("actuator", round(t * 1000)))
        return u

    def on_step(k: int, t: float, loop: Loop) -> None:
        log.append(("on_step", k))

    run(omrctl.Controller(omrctl.Params.paper(1)), _Logged(Plant(), log), Circle(), rate_hz=1000.0, duration=0.003,
        xi0=XI0, sensor=sensor, actuator=actuator, on_step=on_step, observers=[Obs()], block_size=2)  # fmt: skip
    per = [("on_step", 0), ("sensor", 0), ("actuator", 0), ("advance", 0),
           ("on_step", 1), ("sensor", 1), ("actuator", 1), ("update", 0), ("advance", 1),
           ("on_step", 2), ("sensor", 2), ("actuator", 2), ("advance", 2),
           ("on_step", 3), ("sensor", 3), ("actuator", 3), ("update", 2)]  # fmt: skip
    assert log == per


class _DivergesBank:
    """A PlantBank whose row ``row`` becomes NaN in the advance that reaches ``t_bad``."""

    def __init__(self, n: int, row: int, t_bad: float) -> None:
        self.inner, self.row, self.t_bad = PlantBank(n=n), row, t_bad

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("xi", "xi_dot"):
            setattr(self.inner, name, value)
        else:
            object.__setattr__(self, name, value)

    def advance(self, u: Any, dt: float) -> None:
        self.inner.advance(u, dt)
        if self.inner.t >= self.t_bad - 1e-12 and self.t_bad >= 0.0:
            self.inner.xi[self.row] = np.nan
            self.t_bad = -1.0


def test_after_the_advance_several_rows_park_a_diverged_row_and_go_on() -> None:
    xi0 = np.array([[0.1, 0.1, 0.1], [0.15, 0.05, 0.0], [0.12, 0.1, 0.05]])
    rec, ok_rec = Recorder(FIELDS + ("ref",)), Recorder(FIELDS + ("ref",))
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=3)
    loop = run(bank, _DivergesBank(3, 1, 0.02), Circle(), rate_hz=1000.0, duration=0.05, xi0=xi0, observers=[rec])
    ok = run(omrctl.ControllerBank(omrctl.Params.paper(1), n=3), PlantBank(n=3), Circle(), rate_hz=1000.0,
             duration=0.05, xi0=xi0, observers=[ok_rec])  # fmt: skip
    a, b = rec.arrays(), ok_rec.arrays()
    assert loop.completed and loop.samples == 51 and ok.samples == 51
    assert loop.errors == [None, "plant state not finite (diverged)", None] and loop.fail_time[1] == 0.02
    # Failed in the advance to t = 0.02, so sample 20 already sees the row dead.
    assert a["alive"][:20, 1].all() and not a["alive"][20:, 1].any() and a["alive"][:, [0, 2]].all()
    # Parked on the reference at t_{k-1} + dt, which can differ from k dt in the last bit.
    np.testing.assert_allclose(a["xi"][20:, 1], a["ref"][20:, 0], rtol=0.0, atol=1e-17)
    np.testing.assert_array_equal(a["u_plant"][20:, 1], 0.0)
    for k in ("xi", "u_plant"):  # the other rows go on as without the fault
        np.testing.assert_array_equal(a[k][:, [0, 2]], b[k][:, [0, 2]])
    assert np.isfinite(a["xi"]).all() and np.array_equal(a["xi"][:20], b["xi"][:20])


class _DivergesOne(_Logged):
    """The scalar plant whose pose reads NaN from the advance that reaches ``t_bad`` on."""

    def __init__(self, t_bad: float) -> None:
        super().__init__(Plant(), [])
        self.t_bad = t_bad

    @property
    def xi(self) -> Any:
        xi = self.inner.xi
        return (float("nan"),) * 3 if self.inner.t >= self.t_bad - 1e-12 else xi


def _hides_the_state(t: float, plant: Any) -> Any:
    """A sensor that keeps giving the start, so the controller never sees the NaN."""
    return XI0, (0.0, 0.0, 0.0)


@pytest.mark.parametrize("stop", [True, False])
def test_after_the_advance_one_row_stops_at_its_next_sample_unless_told_not_to(stop: bool) -> None:
    """The state the controller does not see is checked with the next sample: the run
    stops there (stop_on_failure) or goes on through it."""
    loop, a = _run(plant=_DivergesOne(0.02), sensor=_hides_the_state, stop_on_failure=stop)
    if stop:
        assert not loop.completed and loop.samples == 21 and loop.errors == ["voltage or state not finite"]
        assert loop.fail_time[0] == 0.02 and np.isnan(a["xi"][20]).all() and np.isfinite(a["xi"][:20]).all()
    else:
        assert loop.completed and loop.samples == 51 and loop.errors == [None]
        assert np.isnan(a["xi"][20:]).all() and np.isfinite(a["u"]).all()


@pytest.mark.parametrize("stop", [True, False])
def test_a_rejected_step_ends_a_one_row_run_either_way(stop: bool) -> None:
    """The controller sees the NaN pose and rejects the step: that always ends the run,
    with the sample kept (NaN outputs)."""
    loop, a = _run(plant=_DivergesOne(0.02), stop_on_failure=stop)
    assert not loop.completed and loop.samples == 21 and loop.fail_time[0] == 0.02
    assert loop.errors[0] is not None and "not finite" in loop.errors[0] and "xi" in loop.errors[0]
    assert np.isnan(a["u"][20]).all() and np.isfinite(a["u"][:20]).all()


def test_a_fault_replaces_the_controller_behind_its_installed_wrapper() -> None:
    """Restart's install wraps a bare controller; at t_f a warm restart (restored from the
    snapshot) is bit for bit the run without it, a cold one is not."""
    _, nominal = _run(duration=0.1)
    out = {}
    for fault in (faults.Restart(t_f=0.05), faults.cold_restart(0.05)):
        first = omrctl.Controller(omrctl.Params.paper(1))
        plant, ctrl = fault.install(Plant(), first)
        assert isinstance(ctrl, faults.Replaceable) and ctrl.inner is first
        loop, out[fault.name] = _run(fault.on_step, plant=plant, ctrl=ctrl, duration=0.1)
        assert loop.controller is ctrl and ctrl.inner is not first
    assert _same(out["restart"], nominal)
    assert not _same(out["cold"], nominal) and np.array_equal(out["cold"]["u"][:50], nominal["u"][:50])


def test_a_mass_change_rebuilds_the_plant_behind_its_installed_wrapper() -> None:
    fault = faults.MassChange(t_f=0.05)
    plant, ctrl = fault.install(Plant(), omrctl.Controller(omrctl.Params.paper(1)))
    m0 = plant.inner.params.m
    _, a = _run(fault.on_step, plant=plant, ctrl=ctrl, duration=0.1)
    _, nominal = _run(duration=0.1)
    assert plant.inner.params.m == pytest.approx(1.3 * m0, rel=1e-15)
    np.testing.assert_array_equal(a["xi"][:51], nominal["xi"][:51])  # the state is kept at t_f
    assert not np.array_equal(a["xi"][52:], nominal["xi"][52:])


def test_the_faults_that_need_the_error_policy_say_so_at_install() -> None:
    bare = omrctl.Controller(omrctl.Params.paper(1))
    for fault in (faults.MissedDeadlines(), faults.Reboot()):
        with pytest.raises(TypeError, match=f"{type(fault).__name__} needs the run's controller to be a HoldOnError"):
            fault.install(Plant(), bare)
        held = faults.HoldOnError(bare)
        assert fault.install(Plant(), held)[1] is held
