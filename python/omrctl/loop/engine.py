"""The sampled closed loop, written once: N >= 1 rows, controller blocks, a plant, hooks.

At each control instant ``t_k = k / rate_hz`` (k = 0..n, n = round(duration * rate_hz))
the loop

1. calls ``on_step(k, t_k, loop)`` (a fault may replace ``loop.plant`` or a controller);
2. reads the plant, through the sensor: ``(xi_m, xi_dot_m) = sensor(t_k, plant)``;
3. evaluates the reference ``(xi_d, xi_d_dot, xi_d_ddot) = reference(t_k)``;
4. steps every controller block on its rows, which evaluates the control law (30)-(32)
   and its adaptive laws (35), (37);
5. passes the commanded voltages through the actuator, ``u_applied = actuate(t_k, u)``;
6. records sample k (into a block of samples handed to the observers when it is full);
7. holds ``u_applied`` over ``[t_k, t_{k+1})`` in the plant (zero-order hold).

The last sample, at ``t_n = duration``, is recorded but its u is not applied.

**Rows.**  One row: a single controller (3-vectors) on a one-row plant, the scalar
:class:`~omrctl.world.plant.Plant` (its fast path) or any plant with n = 1.  Several rows:
one bank, or several banks on disjoint row slices that cover 0..n-1, on a plant of n
rows.

**Failures.**  A row fails when its step is rejected (``StepError``, or ``ok`` False in a
bank) or its voltage or state stops being finite; :attr:`Loop.errors` keeps the message
and :attr:`Loop.fail_time` the time.  With one row the run stops at that sample (the
sample is kept, with NaN outputs if the step was rejected).  With several rows the
failed row is parked: its voltage is 0 and it is put back on the reference after every
step, so that it adds nothing to the sums and maxima from there on, and the others go on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import Any, Protocol

import numpy as np

from .._omrctl import Output, StepError
from ..core._typing import BoolArray, FloatArray
from ..world.actuators import Actuator
from ..world.sensors import Sensor

__all__ = ["Loop", "Block", "Observer", "run", "OUTPUTS", "VECTOR_OUTPUTS"]

_SCHEMA = Output.schema()

VECTOR_OUTPUTS = tuple(name for name, kind, _ in _SCHEMA if kind == "vec3")
"""The controller's vector outputs (n, 3) a block can hold (the core's output table)."""

_FLAGS = tuple(name for name, kind, _ in _SCHEMA if kind == "flag")

OUTPUTS = VECTOR_OUTPUTS + tuple(name for name, kind, _ in _SCHEMA if kind == "scalar" and name != "dt") + _FLAGS
"""Every controller output a block can hold: the core's output table but `dt` (the loop
knows the interval)."""


class Block:
    """Samples k0 .. k0 + m - 1 of a run: ``t`` (m,), the true state ``xi``, ``xi_dot``
    (m, n, 3), the reference ``ref`` (m, 3, 3) (``xi_d``, ``xi_d_dot``, ``xi_d_ddot``),
    the voltages applied ``u_plant`` (m, n, 3), ``alive`` and ``limited`` (m, n) (the
    voltage limit or the actuator acted), and the controller outputs that were asked for
    (:data:`OUTPUTS`, each (m, n, 3) or (m, n))."""

    u: FloatArray  # always held (the voltages commanded)
    saturated: BoolArray  # always held

    def __init__(self, size: int, n: int, outputs: Iterable[str]) -> None:
        self.size = size
        self.k0 = 0
        self.m = 0
        # One row: the state and reference are gathered in lists (cheaper per sample than
        # writing numpy rows) and written into the arrays by commit().
        self.lists: tuple[list[Any], list[Any], list[Any], list[Any]] = ([], [], [], [])
        self.plain_u = False  # one row without an actuator: u_plant is u, limited is saturated
        self.t = np.zeros(size)
        self.xi = np.zeros((size, n, 3))
        self.xi_dot = np.zeros((size, n, 3))
        self.ref = np.zeros((size, 3, 3))
        self.u_plant = np.zeros((size, n, 3))
        self.alive = np.ones((size, n), dtype=np.bool_)
        self.limited = np.zeros((size, n), dtype=np.bool_)
        self.outputs = tuple(o for o in OUTPUTS if o in set(outputs) | {"u", "saturated"})
        for name in self.outputs:
            if name in _FLAGS:
                setattr(self, name, np.zeros((size, n), dtype=np.bool_))
            elif name in VECTOR_OUTPUTS:
                setattr(self, name, np.full((size, n, 3), np.nan))
            else:
                setattr(self, name, np.full((size, n), np.nan))

    @property
    def xi_d(self) -> FloatArray:
        """Reference pose (m, 3)."""
        out: FloatArray = self.ref[: self.m, 0]
        return out

    @property
    def error(self) -> FloatArray:
        """The true tracking error e = xi - xi_d (13), (m, n, 3)."""
        out: FloatArray = self.xi[: self.m] - self.ref[: self.m, 0][:, None, :]
        return out

    def view(self, name: str) -> Any:
        """The filled part of a field."""
        return getattr(self, name)[: self.m]

    def commit(self) -> None:
        """Writes what one row gathered in lists into the arrays."""
        ts, xis, xids, refs = self.lists
        if ts:
            m = len(ts)
            self.t[:m] = ts
            self.xi[:m, 0] = xis
            self.xi_dot[:m, 0] = xids
            self.ref[:m] = refs
            for lst in self.lists:
                lst.clear()
        if self.plain_u:
            self.u_plant[: self.m] = self.u[: self.m]
            self.limited[: self.m] = self.saturated[: self.m]


class Observer(Protocol):
    """Receives every block of samples (``outputs``: the controller outputs it needs)."""

    outputs: tuple[str, ...]

    def update(self, block: Block, loop: Loop) -> None: ...


@dataclass
class Loop:
    """The running closed loop, as the hooks see it.  ``plant`` and the controllers of
    ``blocks`` may be replaced by ``on_step`` (keep the row count)."""

    plant: Any
    blocks: list[tuple[Any, slice]]
    rate_hz: float
    n_steps: int
    rows: int
    single: bool
    k: int = 0
    t: float = 0.0
    completed: bool = True

    def __post_init__(self) -> None:
        self.dt = 1.0 / self.rate_hz
        self.alive: BoolArray = np.ones(self.rows, dtype=np.bool_)
        self.errors: list[str | None] = [None] * self.rows
        self.fail_time: FloatArray = np.full(self.rows, np.nan)
        self.samples = 0

    @property
    def controller(self) -> Any:
        """The controller of the first block."""
        return self.blocks[0][0]

    @controller.setter
    def controller(self, ctrl: Any) -> None:
        self.blocks[0] = (ctrl, self.blocks[0][1])

    def k_of(self, t: float) -> int:
        """The sample index of time t."""
        return round(t * self.rate_hz)

    def fail(self, rows: BoolArray, t: float, message: str, *, keep: bool = True) -> None:
        """Mark ``rows`` failed at ``t`` with ``message`` (an earlier message is kept
        unless ``keep`` is False)."""
        for j in np.flatnonzero(rows).tolist():
            if not (keep and self.errors[j]):
                self.errors[j] = message
        self.fail_time[rows] = t
        self.alive &= ~rows
        if self.single:
            self.completed = False


class _OneRow:
    """A one-row plant in the other form: the scalar :class:`~omrctl.world.plant.Plant` seen
    as rows of arrays (``as_rows``), or a plant of one row of arrays seen as 3-vectors by a
    single controller."""

    n = 1

    def __init__(self, plant: Any, *, as_rows: bool) -> None:
        self.plant = plant
        self.as_rows = as_rows

    def _view(self, v: Any) -> FloatArray:
        out: FloatArray = np.array([v]) if self.as_rows else np.asarray(v)[0]
        return out

    @property
    def t(self) -> float:
        return float(self.plant.t)

    @property
    def xi(self) -> FloatArray:
        return self._view(self.plant.xi)

    @xi.setter
    def xi(self, v: FloatArray) -> None:  # rows: a failed row is parked
        self.plant.reset(v[0], self.plant.xi_dot, self.plant.t)

    @property
    def xi_dot(self) -> FloatArray:
        return self._view(self.plant.xi_dot)

    @xi_dot.setter
    def xi_dot(self, v: FloatArray) -> None:
        self.plant.reset(self.plant.xi, v[0], self.plant.t)

    def reset(self, xi0: Any, xi_dot0: Any, t0: float = 0.0) -> None:
        if self.as_rows:
            xi0, xi_dot0 = (np.broadcast_to(np.asarray(v, dtype=np.float64), (3,)).tolist() for v in (xi0, xi_dot0))
        self.plant.reset(xi0, xi_dot0, t0)

    def advance(self, u: Any, dt: float) -> None:
        uu = np.asarray(u, dtype=np.float64)
        self.plant.advance(uu.reshape(-1)[:3].tolist() if self.as_rows else uu.reshape(1, 3), dt)

    def wheel_speeds(self) -> FloatArray:
        return self._view(self.plant.wheel_speeds())


def _blocks_of(controller: Any) -> tuple[list[tuple[Any, slice]], bool]:
    """(blocks, single) from a controller, a bank or a sequence of (bank, slice)."""
    if isinstance(controller, Sequence) and not hasattr(controller, "step"):
        blocks = [(c, s) for c, s in controller]
        if not blocks:
            raise ValueError("no controller blocks")
        return blocks, False
    if hasattr(controller, "__len__"):
        return [(controller, slice(0, len(controller)))], False
    return [(controller, slice(0, 1))], True


def _check_blocks(blocks: list[tuple[Any, slice]], rows: int) -> None:
    covered = np.zeros(rows, dtype=np.int64)
    for _, sl in blocks:
        covered[sl] += 1
    if not (covered == 1).all():
        raise ValueError(f"controller blocks must cover rows 0..{rows - 1} once each")


class _Engine:
    """One run: the loop body for one row (3-vectors) or for rows of arrays."""

    def __init__(
        self,
        loop: Loop,
        reference: Callable[[float], Any],
        block: Block,
        sensor: Sensor | None,
        actuator: Actuator | None,
        stop: bool,
    ) -> None:
        self.loop = loop
        self.stop = stop
        self.reference = reference
        self.buf = block
        self.sensor = sensor
        self.actuator = actuator
        self.getter = attrgetter(*block.outputs)
        # One row writes into the row's own view, (K, 3) or (K,): a 3-vector into a 3-vector
        # slot is numpy's fast path, a broadcast into (1, 3) is not.
        self.arrays = [getattr(block, name)[:, 0] if loop.single else getattr(block, name) for name in block.outputs]
        self.u_index = block.outputs.index("u")
        self.sat_index = block.outputs.index("saturated")
        self.sample = self._one if loop.single else self._rows  # type: ignore[method-assign]

    def sample(self, t: float, j: int) -> Any:
        """Steps 2-6 for the sample at t into row j of the block; returns the voltages to
        apply (None: the run stops).  Bound to :meth:`_one` or :meth:`_rows` at the start."""
        raise NotImplementedError

    def _read(self, t: float) -> tuple[Any, Any, Any, Any, Any]:
        plant = self.loop.plant
        xi, xid = plant.xi, plant.xi_dot
        xm, xdm = self.sensor(t, plant) if self.sensor is not None else (xi, xid)
        return xi, xid, xm, xdm, self.reference(t)

    def _rows(self, t: float, j: int) -> Any:
        buf = self.buf
        xi, xid, xm, xdm, r = self._read(t)
        buf.t[j] = t
        buf.xi[j] = xi
        buf.xi_dot[j] = xid
        buf.ref[j] = r
        return self._step_rows(t, xm, xdm, r, j)

    def _one(self, t: float, j: int) -> Any:
        loop, buf = self.loop, self.buf
        plant = loop.plant
        xi, xid = plant.xi, plant.xi_dot
        xm, xdm = self.sensor(t, plant) if self.sensor is not None else (xi, xid)
        r = self.reference(t)
        ts, xis, xids, refs = buf.lists
        ts.append(t)
        xis.append(xi)
        xids.append(xid)
        refs.append(r)
        try:
            out = loop.blocks[0][0].step(t, xm, xdm, r[0], r[1], r[2])
        except StepError as exc:
            for name, arr in zip(buf.outputs, self.arrays, strict=True):
                arr[j] = False if name in _FLAGS else np.nan
            buf.u_plant[j] = np.nan
            buf.limited[j] = False
            loop.fail(np.ones(1, dtype=np.bool_), t, str(exc))
            return None
        vals = self.getter(out)
        for arr, v in zip(self.arrays, vals, strict=True):
            arr[j] = v
        u = vals[self.u_index]
        if self.actuator is not None:
            ua = np.asarray(self.actuator(t, u), dtype=np.float64)
            buf.u_plant[j] = ua
            buf.limited[j] = bool(vals[self.sat_index]) or bool((np.abs(ua) < np.abs(u)).any())
            ul = ua.tolist()
        else:
            ul = u.tolist() if isinstance(u, np.ndarray) else [float(v) for v in u]
        if self.stop and not math.isfinite(ul[0] + ul[1] + ul[2] + xi[0] + xi[1] + xi[2] + xid[0] + xid[1] + xid[2]):
            loop.fail(np.ones(1, dtype=np.bool_), t, "voltage or state not finite")
            return None
        return ul

    def _step_rows(self, t: float, xm: Any, xdm: Any, r: Any, j: int) -> Any:
        loop, buf = self.loop, self.buf
        n = loop.rows
        rr = [np.broadcast_to(np.asarray(v, dtype=np.float64), (n, 3)) for v in r]
        ok = np.ones(n, dtype=np.bool_)
        for ctrl, sl in loop.blocks:
            out = ctrl.step(t, xm[sl], xdm[sl], rr[0][sl], rr[1][sl], rr[2][sl])
            for arr, v in zip(self.arrays, self.getter(out), strict=True):
                arr[j, sl] = v
            good = getattr(out, "ok", None)
            if good is not None and not good.all():
                ok[sl] = good
                bad = ~good & loop.alive[sl]
                for i in np.flatnonzero(bad).tolist():
                    loop.errors[sl.start + i] = out.error[i]
        u = buf.u[j]
        sat = buf.saturated[j].copy()
        if self.actuator is not None:
            ua = np.asarray(self.actuator(t, u), dtype=np.float64)
            sat |= (np.abs(ua) < np.abs(u)).any(axis=1)
        else:
            ua = u.copy()
        bad = loop.alive & ~(ok & np.isfinite(ua).all(axis=1))
        if bad.any():
            loop.fail(bad, t, "voltage not finite")
        dead = ~loop.alive
        if dead.any():
            ua[dead] = 0.0
            sat[dead] = False
            for name in ("switch", "det"):
                if name in buf.outputs:
                    getattr(buf, name)[j, dead] = 0.0 if name == "switch" else np.nan
        buf.u_plant[j] = ua
        buf.limited[j] = sat
        buf.alive[j] = loop.alive
        return ua

    def after_advance(self, t_next: float) -> None:
        """Rows of several: marks the rows whose plant state stopped being finite failed and
        parks every failed row on the reference; the others go on, so this never stops the
        run (one row is checked with its next sample, which does)."""
        loop = self.loop
        plant = loop.plant
        if loop.single:
            return
        fin = np.isfinite(plant.xi).all(axis=1) & np.isfinite(plant.xi_dot).all(axis=1)
        badp = loop.alive & ~fin
        if badp.any():
            loop.fail(badp, t_next, "plant state not finite (diverged)", keep=False)
        if not loop.alive.all():
            r1 = np.asarray(self.reference(t_next)[0], dtype=np.float64)
            keep = loop.alive[:, None]
            plant.xi = np.where(keep, plant.xi, r1)
            plant.xi_dot = np.where(keep, plant.xi_dot, 0.0)


def _prepare(controller: Any, plant: Any, xi0: Any, xi_dot0: Any) -> tuple[list[tuple[Any, slice]], bool, Any, int]:
    """(blocks, single, the plant in the controllers' form, rows), the plant reset to
    ``(xi0, xi_dot0)`` at t = 0 if ``xi0`` is given."""
    blocks, single = _blocks_of(controller)
    if single:
        if not isinstance(plant.xi, tuple):
            plant = _OneRow(plant, as_rows=False)
        rows = 1
    else:
        if isinstance(plant.xi, tuple):
            plant = _OneRow(plant, as_rows=True)
        rows = int(np.shape(plant.xi)[0])
        _check_blocks(blocks, rows)
    if xi0 is not None:
        if isinstance(plant.xi, tuple):  # the scalar plant takes 3-vectors
            xi0, xi_dot0 = (np.broadcast_to(np.asarray(v, dtype=np.float64), (3,)).tolist() for v in (xi0, xi_dot0))
        plant.reset(xi0, xi_dot0, 0.0)
    return blocks, single, plant, rows


def _flush(buf: Block, observers: Sequence[Observer], loop: Loop) -> None:
    """Hands the filled block to the observers and starts the next."""
    if buf.m:
        buf.commit()
        for ob in observers:
            ob.update(buf, loop)
        loop.samples += buf.m
        buf.k0 += buf.m
        buf.m = 0


def run(
    controller: Any,
    plant: Any,
    reference: Callable[[float], Any],
    *,
    rate_hz: float,
    duration: float,
    xi0: Any = None,
    xi_dot0: Any = 0.0,
    sensor: Sensor | None = None,
    actuator: Actuator | None = None,
    on_step: Callable[[int, float, Loop], None] | None = None,
    observers: Sequence[Observer] = (),
    block_size: int = 256,
    tick: Callable[[int], None] | None = None,
    ticks: int = 200,
    stop_on_failure: bool = True,
) -> Loop:
    """Runs the closed loop (see the module docstring) and returns its final state.

    Args:
        controller: a single controller (one row), a bank, or a sequence of
            ``(bank, slice)`` blocks that partition the rows.
        plant: the plant (:class:`~omrctl.loop.PlantLike`, or the scalar
            :class:`~omrctl.world.plant.Plant`); reset to ``(xi0, xi_dot0)`` at t = 0 if
            ``xi0`` is given, else used as it is.
        reference: ``reference(t) -> (xi_d, xi_d_dot, xi_d_ddot)``.
        rate_hz, duration: control rate [Hz] and simulated time [s].
        sensor, actuator, on_step: the hooks (:mod:`omrctl.world.sensors`, :mod:`omrctl.world.actuators`).
        observers: receive the samples in blocks of ``block_size``
            (:class:`~omrctl.loop.record.Recorder`, :class:`~omrctl.loop.record.Accumulate`).
        tick: called with a number of steps as they are done, about ``ticks`` times.
        stop_on_failure: one row only: False goes on through non-finite values (a
            rejected step still ends the run).
    """
    if not rate_hz > 0.0:
        raise ValueError("rate_hz must be positive")
    if not duration > 0.0:
        raise ValueError("duration must be positive")
    blocks, single, plant, rows = _prepare(controller, plant, xi0, xi_dot0)
    n = round(duration * rate_hz)
    loop = Loop(plant, blocks, float(rate_hz), n, rows, single)
    needs: set[str] = set().union(*(ob.outputs for ob in observers))
    buf = Block(max(1, min(block_size, n + 1)), rows, needs)
    buf.plain_u = single and actuator is None
    eng = _Engine(loop, reference, buf, sensor, actuator, stop_on_failure)
    dt = loop.dt
    stride = max(1, n // ticks)
    ticked = 0

    for k in range(n + 1):
        t = k * dt
        loop.k, loop.t = k, t
        if on_step is not None:
            on_step(k, t, loop)
        j = buf.m
        u = eng.sample(t, j)
        buf.m = j + 1
        if u is None or k == n:
            break
        if buf.m == buf.size:
            _flush(buf, observers, loop)
        loop.plant.advance(u, dt)
        if not single:
            eng.after_advance(t + dt)
        if tick is not None and (k + 1) % stride == 0:
            tick(stride)
            ticked += stride
    _flush(buf, observers, loop)
    if tick is not None:
        tick(n + 1 - ticked)
    return loop
