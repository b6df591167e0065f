"""Robots other than Section 4's: the robot-size axis of the traction study and the
evaluation (docs/derivation.md §10).

Each robot is a :class:`RobotModel` on a floor of mu = 1 (rubber on a dry floor, so the
recommended preset's traction limit acts), with plausible gear motors: b_i = 0.05 a_i
(V s/rad, as Section 4's motors), the stall rim force at 12 V, 12 a_i / r, one to three
times the wheel's grip.  Every size comes with equal motors and with unequal ones (the
same mean); Section 4's own unequal motors for the robot with a 30 kg payload.
"""

from __future__ import annotations

from .._omrctl import RobotModel

__all__ = ["SIZE_AXIS_MU", "size_axis"]

SIZE_AXIS_MU = 1.0
"""The grip of every robot of the size axis (its model's mu, and the engine's floor)."""


def _robot(m: float, j: float, r: float, l: float, a: tuple[float, float, float]) -> RobotModel:
    return RobotModel.paper().replace(mu=SIZE_AXIS_MU, m=m, J=j, r=r, l=l, a=a, b=tuple(0.05 * x for x in a))


def size_axis() -> dict[str, RobotModel]:
    """The robots of the size axis by name: a 2.5 kg robot (J 0.02 kg m², r 0.03 m,
    l 0.12 m), a compact 10 kg one (J 0.15, r 0.05, l 0.2), a 60 kg platform (J 4, r 0.1,
    l 0.45) and Section 4's robot with a 30 kg payload (m 40, J 0.85), each with equal
    and unequal motors."""
    paper = RobotModel.paper().replace(mu=SIZE_AXIS_MU)
    return {
        "2.5 kg, equal": _robot(2.5, 0.02, 0.03, 0.12, (0.05, 0.05, 0.05)),
        "2.5 kg, unequal": _robot(2.5, 0.02, 0.03, 0.12, (0.04, 0.05, 0.06)),
        "compact 10 kg, equal": _robot(10.0, 0.15, 0.05, 0.2, (0.3, 0.3, 0.3)),
        "compact 10 kg, unequal": _robot(10.0, 0.15, 0.05, 0.2, (0.2, 0.3, 0.4)),
        "60 kg, equal": _robot(60.0, 4.0, 0.1, 0.45, (1.5, 1.5, 1.5)),
        "60 kg, unequal": _robot(60.0, 4.0, 0.1, 0.45, (1.2, 1.5, 1.8)),
        "Section 4 + 30 kg, unequal": paper.replace(m=40.0, J=0.85),
        "Section 4 + 30 kg, equal": _robot(40.0, 0.85, 0.05, 0.4, (0.3, 0.3, 0.3)),
    }
