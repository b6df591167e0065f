"""omrctl.loop.protocols: the duck types the closed loop drives. The package's plants and
controllers have them, and an object written only against them is driven by the loop."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

import omrctl
from omrctl.loop import run
from omrctl.loop.protocols import BankOutputLike, PlantLike, StepOutput
from omrctl.world.plant import PlantBank
from omrctl.world.references import Circle

REF = [np.asarray(v, dtype=np.float64) for v in Circle()(0.0)]


def _properties(protocol: Any) -> list[str]:
    return [k for k, v in vars(protocol).items() if isinstance(v, property)]


class _Integrator:
    """A plant of n rows written against PlantLike only: ξ̈ = u (no inertia, no wheels)."""

    def __init__(self, n: int) -> None:
        self.n, self.t = n, 0.0
        self._xi, self._xi_dot = np.zeros((n, 3)), np.zeros((n, 3))
        self.advanced: list[float] = []

    @property
    def xi(self) -> Any:
        return self._xi

    @property
    def xi_dot(self) -> Any:
        return self._xi_dot

    def reset(self, xi0: npt.ArrayLike, xi_dot0: npt.ArrayLike, t0: float = 0.0) -> None:
        self._xi = np.broadcast_to(np.asarray(xi0, dtype=np.float64), (self.n, 3)).copy()
        self._xi_dot = np.broadcast_to(np.asarray(xi_dot0, dtype=np.float64), (self.n, 3)).copy()
        self.t = t0

    def advance(self, u: npt.ArrayLike, dt: float) -> None:
        self._xi = self._xi + dt * self._xi_dot
        self._xi_dot = self._xi_dot + dt * np.asarray(u, dtype=np.float64)
        self.t += dt
        self.advanced.append(dt)


def test_the_packages_plants_are_plant_like_and_an_incomplete_one_is_not() -> None:
    assert isinstance(PlantBank(n=2), PlantLike)
    assert isinstance(_Integrator(2), PlantLike)

    class NoAdvance:
        n, t = 1, 0.0
        xi = xi_dot = np.zeros((1, 3))

        def reset(self, xi0: Any, xi_dot0: Any, t0: float = 0.0) -> None: ...

    assert not isinstance(NoAdvance(), PlantLike)


def test_a_plant_written_against_the_protocol_is_reset_and_advanced_by_the_loop() -> None:
    plant = _Integrator(2)
    xi0 = np.array([[0.1, 0.1, 0.1], [0.2, 0.0, -0.1]])
    loop = run(omrctl.ControllerBank(omrctl.Params.paper(1), n=2), plant, Circle(), rate_hz=100.0, duration=0.5,
               xi0=xi0)  # fmt: skip
    assert loop.completed and loop.samples == 51
    assert plant.advanced == [0.01] * 50  # held over each period, none after the last sample
    assert abs(plant.t - 0.5) < 1e-12
    assert not np.array_equal(plant.xi, xi0)  # the voltages moved it


def test_the_core_outputs_have_every_field_of_the_protocols() -> None:
    one = omrctl.Controller(omrctl.Params.paper(1)).step(0.0, [0.1, 0.1, 0.1], np.zeros(3), *REF)
    assert _properties(StepOutput) == [name for name, _, _ in omrctl.Output.schema()]
    for name in _properties(StepOutput):
        assert getattr(one, name) is not None, name
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=4)
    out = bank.step(0.0, np.full((4, 3), 0.1), np.zeros((4, 3)), *(np.broadcast_to(r, (4, 3)) for r in REF))
    assert len(bank) == 4
    for name in _properties(BankOutputLike):
        assert np.shape(getattr(out, name))[0] == 4, name
