"""The sampled closed loop, written once: N >= 1 rows, controller blocks, a plant, hooks.

At each control instant ``t_k = k / rate_hz`` (k = 0..n, n = round(duration * rate_hz))
the loop

1. calls the hook ``on_step(k, t_k, loop)``;
2. reads the plant, through the sensor: ``(xi_m, xi_dot_m) = sensor(t_k, plant)``;
3. evaluates the reference ``(xi_d, xi_d_dot, xi_d_ddot) = reference(t_k)``;
4. steps every controller block on its rows, which evaluates the control law (30)-(32)
   and its adaptive laws (35), (37);
5. passes the commanded voltages through the actuator, ``u_applied = actuate(t_k, u)``;
6. records sample k (into a block of samples handed to the observers when it is full);
7. holds ``u_applied`` over ``[t_k, t_{k+1})`` in the plant (zero-order hold);
8. checks the rows after the advance (several rows: a row whose state stopped being
   finite fails, and every failed row is parked; this never stops the run).

The last sample, at ``t_n = duration``, is recorded but its u is not applied.  Steps 2-6
are one body (:meth:`_Engine.sample`) over the row form of the run.

**Hooks** (the contract).  The loop keeps its own references to the plant and the
controller blocks it starts with; a hook cannot replace them.

* ``on_step(k, t_k, loop)`` runs before sample k is read (k = 0..n), after the plant
  advanced to t_k.  It may read everything on :class:`Loop` and change the *state* of
  ``loop.plant`` and ``loop.controller`` through their methods (``reset``, ``restore``,
  a wrapper's settings).  Assigning ``loop.plant``, ``loop.controller`` or
  ``loop.blocks`` raises ``AttributeError``.  To change what is behind the plant or a
  controller during a run, wrap it before the run and replace the wrapper's inner object
  (the faults' ``install`` step, :mod:`omrctl.studies.faults.hooks`).  It returns None;
  any other return value raises ``TypeError`` (a hook does not stop a run).
* ``sensor(t_k, plant) -> (xi_m, xi_dot_m)`` runs in step 2, once per sample: what the
  controllers see (None: the true state).
* ``actuator(t_k, u) -> u_applied`` runs in step 5, once per sample that was not
  rejected: what the plant gets; a wheel it lowers below ``|u|`` counts as ``limited``.
* Observers (``update(block, loop)``) run when a block of samples is full and at the end.

The run stops early only on a failure of its single row (below); the checks of step 8
never stop it.

**Rows.**  One row: a single controller (3-vectors) on a one-row plant, the scalar
:class:`~omrctl.world.plant.Plant` (its fast path) or any plant with n = 1.  Several rows:
one bank, or several banks on disjoint row slices that cover 0..n-1, on a plant of n
rows.

**Failures.**  A row fails when its step is rejected (``StepError``, or ``ok`` False in a
bank) or its voltage or state stops being finite; :attr:`Loop.errors` keeps the message
and :attr:`Loop.fail_time` the time.  With one row the run stops at that sample (the
sample is kept, with NaN outputs if the step was rejected; a state that stopped being
finite in the advance is found at the next sample; with ``stop_on_failure`` False only a
rejected step stops it).  With several rows the failed row is
parked: its voltage is 0 and it is put back on the reference after every step, so that
it adds nothing to the sums and maxima from there on, and the others go on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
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


_FIXED = (
    "Loop.{0} cannot be replaced during a run: the loop keeps the {0} it started with. "
    "Change its state through its methods, or wrap it before the run (a fault's install step)."
)


class Loop:
    """The running closed loop, as the hooks see it (the contract: the module docstring).
    ``plant``, ``blocks`` and ``controller`` are read-only: the run keeps the objects it
    started with, and assigning one raises ``AttributeError``."""

    def __init__(
        self, plant: Any, blocks: Sequence[tuple[Any, slice]], rate_hz: float, n_steps: int, rows: int, single: bool
    ) -> None:
        self._plant = plant
        self._blocks = tuple(blocks)
        self.rate_hz = rate_hz
        self.n_steps = n_steps
        self.rows = rows
        self.single = single
        self.k = 0
        self.t = 0.0
        self.completed = True
        self.dt = 1.0 / self.rate_hz
        self.alive: BoolArray = np.ones(self.rows, dtype=np.bool_)
        self.errors: list[str | None] = [None] * self.rows
        self.fail_time: FloatArray = np.full(self.rows, np.nan)
        self.samples = 0

    @property
    def plant(self) -> Any:
        """The plant the run drives (in the controllers' form)."""
        return self._plant

    @plant.setter
    def plant(self, _: Any) -> None:
        raise AttributeError(_FIXED.format("plant"))

    @property
    def blocks(self) -> tuple[tuple[Any, slice], ...]:
        """The controller blocks, ``(controller, rows)``."""
        return self._blocks

    @blocks.setter
    def blocks(self, _: Any) -> None:
        raise AttributeError(_FIXED.format("blocks"))

    @property
    def controller(self) -> Any:
        """The controller of the first block."""
        return self._blocks[0][0]

    @controller.setter
    def controller(self, _: Any) -> None:
        raise AttributeError(_FIXED.format("controller"))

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


class _Vector:
    """One row held as 3-vectors: a single controller; the samples are gathered in lists
    (cheaper per sample than numpy rows), a rejected step or a non-finite value stops the
    run."""

    def __init__(self, eng: _Engine) -> None:
        self.loop, self.buf, self.stop = eng.loop, eng.buf, eng.stop
        self.ctrl = eng.blocks[0][0]
        self.lists = eng.buf.lists

    def record(self, j: int, t: float, xi: Any, xid: Any, r: Any) -> None:
        ts, xis, xids, refs = self.lists
        ts.append(t)
        xis.append(xi)
        xids.append(xid)
        refs.append(r)

    def step(self, eng: _Engine, t: float, xm: Any, xdm: Any, r: Any, j: int) -> tuple[Any, Any] | None:
        try:
            out = self.ctrl.step(t, xm, xdm, r[0], r[1], r[2])
        except StepError as exc:
            for name, arr in zip(eng.names, eng.arrays, strict=True):
                arr[j] = False if name in _FLAGS else np.nan
            self.buf.u_plant[j] = np.nan
            self.buf.limited[j] = False
            self.loop.fail(np.ones(1, dtype=np.bool_), t, str(exc))
            return None
        vals = eng.getter(out)
        for arr, v in zip(eng.arrays, vals, strict=True):
            arr[j] = v
        return vals[eng.u_index], vals[eng.sat_index]

    def settle(self, t: float, j: int, u: Any, ua: Any, sat: Any, xi: Any, xid: Any) -> Any:
        if ua is not None:
            self.buf.u_plant[j] = ua
            self.buf.limited[j] = sat
            ul = ua.tolist()
        else:  # u_plant and limited are u and saturated (Block.commit)
            ul = u.tolist() if isinstance(u, np.ndarray) else [float(v) for v in u]
        if self.stop and not math.isfinite(ul[0] + ul[1] + ul[2] + xi[0] + xi[1] + xi[2] + xid[0] + xid[1] + xid[2]):
            self.loop.fail(np.ones(1, dtype=np.bool_), t, "voltage or state not finite")
            return None
        return ul

    def after_advance(self, t_next: float, reference: Callable[[float], Any]) -> None:
        """One row is checked with its next sample (:meth:`settle`), which stops the run."""


class _Arrays:
    """Rows of arrays (n, 3): banks on row slices; a failed row is parked, the others go
    on."""

    def __init__(self, eng: _Engine) -> None:
        self.loop, self.buf, self.blocks, self.plant = eng.loop, eng.buf, eng.blocks, eng.plant
        self.ok = np.ones(eng.loop.rows, dtype=np.bool_)

    def record(self, j: int, t: float, xi: Any, xid: Any, r: Any) -> None:
        buf = self.buf
        buf.t[j] = t
        buf.xi[j] = xi
        buf.xi_dot[j] = xid
        buf.ref[j] = r

    def step(self, eng: _Engine, t: float, xm: Any, xdm: Any, r: Any, j: int) -> tuple[Any, Any] | None:
        loop = self.loop
        rr = [np.broadcast_to(np.asarray(v, dtype=np.float64), (loop.rows, 3)) for v in r]
        self.ok = ok = np.ones(loop.rows, dtype=np.bool_)
        for ctrl, sl in self.blocks:
            out = ctrl.step(t, xm[sl], xdm[sl], rr[0][sl], rr[1][sl], rr[2][sl])
            for arr, v in zip(eng.arrays, eng.getter(out), strict=True):
                arr[j, sl] = v
            good = getattr(out, "ok", None)
            if good is not None and not good.all():
                ok[sl] = good
                bad = ~good & loop.alive[sl]
                for i in np.flatnonzero(bad).tolist():
                    loop.errors[sl.start + i] = out.error[i]
        return self.buf.u[j], self.buf.saturated[j].copy()

    def settle(self, t: float, j: int, u: Any, ua: Any, sat: Any, xi: Any, xid: Any) -> Any:
        loop, buf = self.loop, self.buf
        if ua is None:
            ua = u.copy()
        bad = loop.alive & ~(self.ok & np.isfinite(ua).all(axis=1))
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

    def after_advance(self, t_next: float, reference: Callable[[float], Any]) -> None:
        """Marks the rows whose plant state stopped being finite failed and parks every
        failed row on the reference; the others go on, so this never stops the run."""
        loop, plant = self.loop, self.plant
        fin = np.isfinite(plant.xi).all(axis=1) & np.isfinite(plant.xi_dot).all(axis=1)
        badp = loop.alive & ~fin
        if badp.any():
            loop.fail(badp, t_next, "plant state not finite (diverged)", keep=False)
        if not loop.alive.all():
            r1 = np.asarray(reference(t_next)[0], dtype=np.float64)
            keep = loop.alive[:, None]
            plant.xi = np.where(keep, plant.xi, r1)
            plant.xi_dot = np.where(keep, plant.xi_dot, 0.0)


class _Engine:
    """One run: the loop body (:meth:`sample`, written once) over the row form of the run,
    :class:`_Vector` (one row, 3-vectors) or :class:`_Arrays` (rows of arrays).  It keeps
    its own references to the plant and the controller blocks, the ones the run started
    with."""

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
        self.plant = loop.plant
        self.blocks = loop.blocks
        self.stop = stop
        self.reference = reference
        self.buf = block
        self.sensor = sensor
        self.actuator = actuator
        self.names = block.outputs
        self.getter = attrgetter(*block.outputs)
        # One row writes into the row's own view, (K, 3) or (K,): a 3-vector into a 3-vector
        # slot is numpy's fast path, a broadcast into (1, 3) is not.
        self.arrays = [getattr(block, name)[:, 0] if loop.single else getattr(block, name) for name in block.outputs]
        self.u_index = block.outputs.index("u")
        self.sat_index = block.outputs.index("saturated")
        self.form: _Vector | _Arrays = _Vector(self) if loop.single else _Arrays(self)

    def sample(self, t: float, j: int) -> Any:
        """Steps 2-6 for the sample at t into row j of the block; returns the voltages to
        apply (None: the run stops)."""
        plant, form = self.plant, self.form
        xi, xid = plant.xi, plant.xi_dot
        xm, xdm = self.sensor(t, plant) if self.sensor is not None else (xi, xid)
        r = self.reference(t)
        form.record(j, t, xi, xid, r)
        got = form.step(self, t, xm, xdm, r, j)
        if got is None:
            return None
        u, sat = got
        ua = None
        if self.actuator is not None:
            ua = np.asarray(self.actuator(t, u), dtype=np.float64)
            sat = sat | (np.abs(ua) < np.abs(u)).any(axis=-1)
        return form.settle(t, j, u, ua, sat, xi, xid)

    def after_advance(self, t_next: float) -> None:
        """After the plant advanced to ``t_next``: the row form's checks (never stops)."""
        self.form.after_advance(t_next, self.reference)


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
            got = on_step(k, t, loop)
            if got is not None:
                raise TypeError(f"on_step returned {type(got).__name__}, not None: a hook cannot stop the run")
        j = buf.m
        u = eng.sample(t, j)
        buf.m = j + 1
        if u is None or k == n:
            break
        if buf.m == buf.size:
            _flush(buf, observers, loop)
        eng.plant.advance(u, dt)
        eng.after_advance(t + dt)
        if tick is not None and (k + 1) % stride == 0:
            tick(stride)
            ticked += stride
    _flush(buf, observers, loop)
    if tick is not None:
        tick(n + 1 - ticked)
    return loop
