"""What the closed loop drives: plants and controllers, as duck types.

A **plant** of N rows (:class:`PlantLike`) holds ``n``, ``t``, ``xi`` and ``xi_dot``
(arrays of shape (n, 3): the pose ``[x_p, y_p, theta]`` with theta unwrapped, and the
world-frame velocity), ``reset(xi0, xi_dot0, t0=0.0)`` (broadcasting to (n, 3)) and
``advance(u, dt)`` (the voltages u, (n, 3), held over dt).  ``wheel_speeds()`` (n, 3)
[rad/s] is optional; sensors that read encoders need it.  A writable ``disturbance``
attribute (``d(t)`` broadcastable to (n, 3), a generalised world force [N, N, N m]) lets
the loop attach a disturbance.  :class:`omrctl.world.plant.PlantBank` is one; the scalar
:class:`omrctl.world.plant.Plant` is the one-row fast path (its state is tuples of floats).

A **controller** takes one row: ``step(t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)`` with
3-vectors, returning an object with the fields of :class:`StepOutput`
(:class:`omrctl.Controller` and any Python object with that ``step``).  A **bank** takes
N rows at once, arrays (N, 3), and has ``__len__``; its output has the fields with a
leading axis N, and optionally ``ok`` (N,) and ``error`` (messages of rejected rows)
(:class:`omrctl.ControllerBank`, the baselines' banks).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy.typing as npt

from ..core._typing import BoolArray, FloatArray, Vec3, Vec3Like

__all__ = ["PlantLike", "StepOutput", "Controller", "BankController", "Disturbance"]

Disturbance = Callable[[float], "npt.ArrayLike"]
"""``d(t)``: a generalised force broadcastable to the plant's (n, 3)."""


@runtime_checkable
class PlantLike(Protocol):
    """A plant of ``n`` rows (see the module docstring)."""

    n: Any
    t: float

    @property
    def xi(self) -> FloatArray: ...
    @property
    def xi_dot(self) -> FloatArray: ...
    def reset(self, xi0: npt.ArrayLike, xi_dot0: npt.ArrayLike, t0: float = 0.0) -> None: ...
    def advance(self, u: npt.ArrayLike, dt: float) -> None: ...


class StepOutput(Protocol):
    """What ``controller.step`` returns (attribute access only).

    Vectors are length-3 sequences of floats or numpy arrays.
    """

    @property
    def u(self) -> Vec3Like: ...  # applied wheel voltages (30), after saturation
    @property
    def u_a(self) -> Vec3Like: ...  # adaptive linearising part (27)/(31)
    @property
    def u_s(self) -> Vec3Like: ...  # sliding-mode part (31)
    @property
    def switch(self) -> float: ...  # smooth switching value varrho (32)
    @property
    def s(self) -> Vec3Like: ...  # error metric s (20)
    @property
    def eps(self) -> Vec3Like: ...  # transformed error epsilon (18)
    @property
    def e(self) -> Vec3Like: ...  # tracking error e (13) as seen by the controller
    @property
    def rho(self) -> Vec3Like: ...  # performance function rho (15)
    @property
    def det(self) -> float: ...  # det(Y_a^T theta_hat_a) of (32)
    @property
    def s_hat(self) -> Vec3Like: ...  # serial-parallel model state (35)
    @property
    def eta_hat(self) -> Vec3Like: ...  # estimate of the unknown dynamics (24)
    @property
    def force_scale(self) -> float: ...  # traction limit's force scale (D10)
    @property
    def saturated(self) -> bool: ...  # voltage limit active
    @property
    def traction_limited(self) -> bool: ...  # traction limit active (D10)
    @property
    def funnel_violated(self) -> bool: ...  # |e_i| >= rho_i for some i
    @property
    def gain_capped(self) -> bool: ...  # the sampled-data cap limited the SMC gain (D4)


class Controller(Protocol):
    """One row: it is passed 3-vectors (tuples of floats from the scalar plant)."""

    def step(
        self,
        t: float,
        xi: Vec3,
        xi_dot: Vec3,
        xi_d: Vec3,
        xi_d_dot: Vec3,
        xi_d_ddot: Vec3,
    ) -> StepOutput: ...


class BankOutputLike(Protocol):
    """A bank's step output: the fields of :class:`StepOutput` with a leading axis N."""

    @property
    def u(self) -> FloatArray: ...
    @property
    def switch(self) -> FloatArray: ...
    @property
    def det(self) -> FloatArray: ...
    @property
    def saturated(self) -> BoolArray: ...


class BankController(Protocol):
    """N rows: arrays (N, 3) in, a :class:`BankOutputLike` out."""

    def __len__(self) -> int: ...

    def step(
        self,
        t: float,
        xi: npt.ArrayLike,
        xi_dot: npt.ArrayLike,
        xi_d: npt.ArrayLike,
        xi_d_dot: npt.ArrayLike,
        xi_d_ddot: npt.ArrayLike,
    ) -> Any: ...
