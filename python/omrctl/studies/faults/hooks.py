"""The faults: each is a set of closed-loop hooks (:mod:`omrctl.loop.engine`) switched on
at ``t_f`` for ``length`` seconds.

The loop keeps the plant and the controller it starts with (its hook contract), so a
fault that changes what is behind them during the run wraps them first, in its
:meth:`Fault.install` step, called once before the run; its ``on_step`` then replaces the
``inner`` of the wrapper (:class:`Replaceable`, or :class:`HoldOnError` for a controller).

* :class:`WheelStops`: wheel 1 gets 0 V whatever is commanded (an actuator); its motor
  still drags through b_1 omega_1.
* :class:`MassChange`: the mass jumps to ``factor`` m at t_f: the plant behind the
  installed :class:`Replaceable` is rebuilt with the new constant, keeping its state.
* :class:`Push`: an external force along x (a disturbance).
* :class:`StaleSensor`: the controller keeps getting the xi, xi_dot of t_f while t
  advances (a sensor, :class:`omrctl.loop.Held`).
* :class:`Restart`: at t_f the controller is snapshotted, pickled, and a new
  ``Controller(params)`` is restored from it (warm), or a new one starts cold; it
  replaces the inner controller of the run's :class:`HoldOnError` (or of the
  :class:`Replaceable` installed around any other controller).

The faults a robot meets in service:

* :class:`MissedDeadlines`: ``count`` control samples in a row come ``late`` periods
  apart (the loop overran); meanwhile the plant runs on with the held voltage;
* :class:`Glitch`: one sample of the measured pose is off by ``offset`` (an encoder or
  odometry glitch); :class:`StaleSensor` with 50 ms is a sensor dropout;
* :class:`BrownOut`: the supply clips every wheel voltage to ``volts`` for ``length`` s;
* :class:`StalledWheel`: wheel 1 is blocked (omega_1 = 0) for ``length`` s;
* :class:`Reboot`: at t_f a new ``Controller`` is restored from a snapshot taken ``age``
  s earlier (serialised through ``to_dict``), or from that snapshot with one bit flipped
  (``corrupt``), which is rejected, so the new controller starts cold.

Every step goes through :class:`HoldOnError`, the firmware's policy for a rejected step
(docs/firmware.md): the error is recorded, the state is checked to be untouched, and the
previous voltage (``Controller.last_u``) is held for that sample.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..._omrctl import Controller, Snapshot, StepError
from ...loop import Held, Loop, Sensor, SupplyLimit

__all__ = [
    "Fault",
    "Replaceable",
    "WheelStops",
    "MassChange",
    "Push",
    "StaleSensor",
    "Restart",
    "cold_restart",
    "all_faults",
    "HoldOnError",
    "MissedDeadlines",
    "Glitch",
    "BrownOut",
    "StalledWheel",
    "Reboot",
    "flip_bit",
    "service_faults",
]


class Replaceable:
    """A plant or a controller whose ``inner`` object a hook may replace during a run:
    installed before the run (:meth:`Fault.install`), it is the object the loop keeps.
    Everything else is ``inner``'s."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def _replaceable(controller: Any) -> Any:
    """``controller`` if a hook can replace its inner controller, else a
    :class:`Replaceable` around it."""
    return controller if isinstance(controller, (HoldOnError, Replaceable)) else Replaceable(controller)


def _hold_on_error(controller: Any, fault: str) -> HoldOnError:
    if not isinstance(controller, HoldOnError):
        raise TypeError(f"{fault} needs the run's controller to be a HoldOnError, got {type(controller).__name__}")
    return controller


class HoldOnError:
    """The firmware's policy for a rejected step, around ``inner``: a ``StepError`` is
    recorded (``errors``: (t, message)), the snapshot is checked to be bitwise what it
    was (``intact``), and the sample gets the previous output with ``u = last_u()`` (the
    voltage held).  ``skip(t)`` True: the sample is missed (the controller is not stepped,
    the previous output is held: a late loop).  Everything else is ``inner``'s."""

    def __init__(self, inner: Any, skip: Callable[[float], bool] | None = None) -> None:
        self.inner = inner
        self.skip = skip
        self.errors: list[tuple[float, str]] = []
        self.intact = True
        self.missed = 0
        self.last: Any = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def step(self, t: float, *args: Any) -> Any:
        if self.last is not None and self.skip is not None and self.skip(t):
            self.missed += 1
            return self.last
        before = self.inner.snapshot()
        try:
            out = self.inner.step(t, *args)
        except StepError as exc:
            self.errors.append((t, str(exc)))
            self.intact = self.intact and self.inner.snapshot() == before
            if self.last is None:
                raise
            fields = vars(self.last) if isinstance(self.last, SimpleNamespace) else self.last.to_dict()
            held = SimpleNamespace(**fields)
            held.u = np.asarray(self.inner.last_u(), dtype=np.float64)
            self.last = held
            return held
        self.last = out
        return out


@dataclass
class Fault:
    """No fault; the base of the others. ``t_f`` is the onset, ``length`` the duration."""

    name: str = "nominal"
    t_f: float = 10.0
    length: float = 0.0
    title: str = "nominal"

    def active(self, t: float) -> bool:
        """Is the fault on at time t?"""
        return self.t_f <= t < self.t_f + self.length

    def sensor(self) -> Sensor | None:
        """How the controller sees the plant (None: the true state)."""
        return None

    def actuate(self, t: float, u: Any) -> Any:
        """What the wheels get when ``u`` is commanded."""
        return u

    def disturbance(self) -> Callable[[float], tuple[float, float, float]] | None:
        """An external force on the plant, or None."""
        return None

    def install(self, plant: Any, controller: Any) -> tuple[Any, Any]:
        """Called once before the run: the plant and the controller the run will drive,
        wrapped if the fault changes what is behind them during the run (the loop keeps
        the objects it starts with)."""
        return plant, controller

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        """Called before sample k (the loop's ``on_step`` hook); may change the state of
        ``loop.plant`` and ``loop.controller`` or the inner object of what
        :meth:`install` wrapped, not replace them."""


@dataclass
class WheelStops(Fault):
    name: str = "wheel"
    length: float = 0.5
    title: str = "wheel 1 receives 0 V for 0.5 s"

    def actuate(self, t: float, u: Any) -> Any:
        return [0.0, float(u[1]), float(u[2])] if self.active(t) else u


@dataclass
class MassChange(Fault):
    name: str = "mass"
    factor: float = 1.3
    title: str = "mass m → 1.3 m at t_f (plant rebuilt, state kept)"

    def install(self, plant: Any, controller: Any) -> tuple[Any, Any]:
        return Replaceable(plant), controller

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == loop.k_of(self.t_f):
            p = loop.plant
            p.inner = p.inner.with_params(p.inner.params.scaled({"m": self.factor}))


@dataclass
class Push(Fault):
    name: str = "push"
    length: float = 0.2
    force: float = 200.0
    title: str = "push out of the funnel: 200 N along x for 0.2 s"

    def disturbance(self) -> Callable[[float], tuple[float, float, float]]:
        t0, t1, f = self.t_f, self.t_f + self.length, self.force

        def d(t: float) -> tuple[float, float, float]:
            return (f, 0.0, 0.0) if t0 <= t < t1 else (0.0, 0.0, 0.0)

        return d


@dataclass
class StaleSensor(Fault):
    name: str = "stale"
    length: float = 0.2
    title: str = "sensor frozen for 0.2 s (same ξ, ξ̇ while t advances)"

    def sensor(self) -> Sensor:
        return Held(self.t_f, self.length)


@dataclass
class Restart(Fault):
    name: str = "restart"
    warm: bool = True
    title: str = "restart at t_f: snapshot → pickle → new Controller → restore"

    def install(self, plant: Any, controller: Any) -> tuple[Any, Any]:
        return plant, _replaceable(controller)

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == loop.k_of(self.t_f):
            old = loop.controller  # the run's error policy (HoldOnError) stays around it
            fresh = Controller(old.params)
            if self.warm:
                fresh.restore(pickle.loads(pickle.dumps(old.snapshot())))
            old.inner = fresh


def cold_restart(t_f: float = 10.0) -> Restart:
    """A restart without a restore."""
    return Restart(name="cold", warm=False, t_f=t_f, title="cold restart at t_f: new Controller, no restore")


@dataclass
class MissedDeadlines(Fault):
    """From t_f, ``count`` control samples come ``late`` periods apart instead of one: the
    controller is stepped only at t_f + (j + 1) late h - h (j < count), with the interval
    ``late`` h; in between the loop holds the previous output and the plant runs on with
    its voltage.  An interval above ``dt_max`` is rejected (:class:`HoldOnError`).  Needs
    the run's controller to be a :class:`HoldOnError` (as :func:`omrctl.studies.faults.run`'s is).
    """

    name: str = "late"
    late: int = 10
    count: int = 1
    title: str = "missed deadlines"

    def install(self, plant: Any, controller: Any) -> tuple[Any, Any]:
        return plant, _hold_on_error(controller, type(self).__name__)

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == 0:
            self.length = self.late * self.count / loop.rate_hz
            kf, late, count = loop.k_of(self.t_f), self.late, self.count

            def skip(tt: float) -> bool:
                j = loop.k_of(tt) - kf
                return 0 <= j < late * count and j % late != late - 1

            loop.controller.skip = skip


@dataclass
class _Spike:
    """The true state, with ``offset`` added to the pose on the sample at ``t``."""

    t: float
    offset: tuple[float, float, float]

    def __call__(self, t: float, plant: Any) -> tuple[Any, Any]:
        xi, xi_dot = plant.xi, plant.xi_dot
        if abs(t - self.t) < 1e-9:
            xi = tuple(float(a) + b for a, b in zip(xi, self.offset, strict=True))
        return xi, xi_dot


@dataclass
class Glitch(Fault):
    name: str = "glitch"
    offset: tuple[float, float, float] = (1.0, 0.0, 0.0)
    title: str = "encoder glitch: x_p measured 1 m off for one sample"

    def sensor(self) -> Sensor:
        return _Spike(self.t_f, self.offset)


@dataclass
class BrownOut(Fault):
    """The supply clips every wheel voltage to ``volts`` over the window; with ``push``
    > 0, a push of that force along x for 0.2 s starts 0.5 s into it (the circle alone
    needs about 0.3 V, so the limit only bites when something asks for more)."""

    name: str = "brownout"
    length: float = 2.0
    volts: float = 6.0
    push: float = 0.0
    title: str = "brown-out: the supply clips every wheel to ±6 V for 2 s"

    def actuate(self, t: float, u: Any) -> Any:
        return SupplyLimit(self.volts)(t, u) if self.active(t) else u

    def disturbance(self) -> Callable[[float], tuple[float, float, float]] | None:
        if self.push <= 0.0:
            return None
        return Push(t_f=self.t_f + 0.5, force=self.push).disturbance()


@dataclass
class StalledWheel(Fault):
    """Wheel 1 blocked (omega_1 = 0) over the window.  Modelled as an ideal, rigid stop:
    before every sample in the window the plant's velocity gets the impulse of the
    constraint h_1 xi_dot = 0 (h_1 the wheel's row of H(theta), eq (5)) that least
    changes the kinetic energy, xi_dot -= M^-1 h_1 (h_1 xi_dot) / (h_1 M^-1 h_1).  Within
    a sample the motor's torque moves the wheel again by O(a h^2); its voltage is applied
    as commanded, and the stop absorbs it."""

    name: str = "stall"
    length: float = 1.0
    wheel: int = 0
    title: str = "wheel 1 blocked (ω_1 = 0) for 1 s"

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if not self.active(t):
            return
        plant = loop.plant
        p = plant.params
        th = float(plant.xi[2])
        phi = math.pi * 2.0 / 3.0 * self.wheel  # PHI[wheel]
        h = np.array([-math.sin(th + phi), math.cos(th + phi), p.l])
        m_inv = 1.0 / np.diag(p.mass_matrix())
        v = np.asarray(plant.xi_dot, dtype=np.float64)
        v = v - m_inv * h * (h @ v) / (h @ (m_inv * h))
        plant.reset(plant.xi, tuple(v.tolist()), plant.t)


def flip_bit(d: dict[str, Any], key: str, index: int, bit: int) -> dict[str, Any]:
    """A copy of a snapshot dict with bit ``bit`` of element ``index`` (flat) of the float
    field ``key`` flipped (in the snapshot's dtype)."""
    out = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in d.items()}
    a = np.array(out[key], copy=True)
    a = a.reshape(-1) if a.ndim else a.reshape(1)
    bits = a.view(np.uint64 if a.dtype == np.float64 else np.uint32)
    bits[index] ^= bits.dtype.type(1 << bit)
    shape = np.shape(d[key])
    out[key] = a.reshape(shape) if shape else type(d[key])(a[0])
    return out


@dataclass
class Reboot(Fault):
    """At t_f a new ``Controller(params)`` is restored from the snapshot of ``age`` s
    earlier, after ``to_dict`` (what a firmware keeps in flash) and ``from_dict``.  With
    ``corrupt``, one bit of that dict is flipped first (``theta_b_hat[0]``, bit 40):
    ``from_dict`` rejects it (``rejected`` keeps the message), and the new controller
    starts cold.  The run's controller must be a :class:`HoldOnError`; its inner
    controller is replaced."""

    name: str = "reboot"
    age: float = 1.0
    corrupt: bool = False
    title: str = "reboot at t_f, restored from the snapshot of 1 s earlier"
    saved: dict[str, Any] | None = field(default=None, repr=False)
    rejected: str | None = None

    def install(self, plant: Any, controller: Any) -> tuple[Any, Any]:
        return plant, _hold_on_error(controller, type(self).__name__)

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == loop.k_of(self.t_f - self.age):
            self.saved = loop.controller.snapshot().to_dict()
        if k == loop.k_of(self.t_f) and self.saved is not None:
            fresh = Controller(loop.controller.params)
            d = flip_bit(self.saved, "theta_b_hat", 0, 40) if self.corrupt else self.saved
            try:
                fresh.restore(Snapshot.from_dict(d))
            except ValueError as exc:
                self.rejected = str(exc)
            loop.controller.inner = fresh


def all_faults(t_f: float) -> list[Fault]:
    """The five faults, with a milder contrast for the two that leave the funnel."""
    return [
        WheelStops(t_f=t_f),
        MassChange(t_f=t_f),
        Push(name="push_inside", force=100.0, t_f=t_f, title="push inside the funnel: 100 N along x for 0.2 s"),
        Push(t_f=t_f),
        StaleSensor(name="stale_0.1s", length=0.1, t_f=t_f, title="sensor frozen for 0.1 s"),
        StaleSensor(t_f=t_f),
        Restart(t_f=t_f),
        cold_restart(t_f),
    ]


def service_faults(t_f: float) -> list[Fault]:
    """The faults a robot meets in service: missed deadlines, sensor dropout,
    encoder glitch, brown-out, stalled wheel, reboot, corrupted snapshot."""
    return [
        MissedDeadlines(name="late_10x", late=10, t_f=t_f, title="one sample 10 periods late (dt = 10 ms)"),
        MissedDeadlines(
            name="late_10x_burst", late=10, count=5, t_f=t_f, title="5 samples in a row 10 periods late (50 ms)"
        ),
        MissedDeadlines(name="late_100x", late=100, t_f=t_f, title="one sample 100 periods late (dt = 100 ms)"),
        MissedDeadlines(
            name="late_100x_burst", late=100, count=5, t_f=t_f, title="5 samples in a row 100 periods late (0.5 s)"
        ),
        MissedDeadlines(
            name="stall_over_dt_max", late=1500, t_f=t_f, title="one sample 1.5 s late (> dt_max = 1 s): rejected"
        ),
        StaleSensor(name="dropout", length=0.05, t_f=t_f, title="sensor dropout: the same measurement for 50 ms"),
        Glitch(t_f=t_f),
        BrownOut(t_f=t_f),
        BrownOut(
            name="brownout_push",
            push=100.0,
            t_f=t_f,
            title="brown-out to ±6 V for 2 s, with a 100 N × 0.2 s push 0.5 s into it",
        ),
        StalledWheel(t_f=t_f),
        Reboot(t_f=t_f),
        Reboot(
            name="reboot_corrupt",
            corrupt=True,
            t_f=t_f,
            title="reboot from a corrupted snapshot (one bit flipped): rejected, cold start",
        ),
    ]
