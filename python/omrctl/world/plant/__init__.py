"""Three-wheeled omnidirectional mobile robot (OMR) plant, paper Section 2.2.

The model is (11), written once in :mod:`omrctl.world.plant.dynamics` (the equations are
stated there, with the options' extensions), and integrated by classical RK4 with the
input held over each control period (zero-order hold):

* :class:`Plant`: one robot on Python floats, the fast path of a single run;
* :class:`PlantBank`: N robots on numpy rows, for Monte Carlo studies and the
  evaluation; it satisfies the closed loop's plant protocol
  (:class:`omrctl.loop.PlantLike`), and :class:`Plant` is its one-row fast path.

:class:`PlantParams` holds the robot's constants (:class:`PlantRows` those of N robots as
arrays, with (11) read backwards for the baselines' model), :class:`PlantOptions` the unmodelled
dynamics beyond the paper's (wheel friction, a payload with an offset centre of mass, a
floor slope, a scaled h).  The measurement models on 3-vectors (:class:`SensorNoise`,
:class:`WheelSpeedNoise`, :class:`DelayLine`) are here too.
"""

from ...core._typing import Vec3, Vec3Like
from .bank import PlantBank
from .dynamics import PHI
from .kinematics import (
    h_inv_t_times_rows,
    h_matrix,
    h_matrix_inv,
    h_rows,
    h_t_times_rows,
    h_times_rows,
    velocity_from_wheel_speeds,
    wheel_speeds,
)
from .options import Payload, PlantOptions, Slope, WheelFriction
from .params import PlantParams
from .rows import PlantRows
from .scalar import Plant
from .sensing import DelayLine, SensorNoise, WheelSpeedNoise
from .unknown import (
    ArrayDisturbance,
    ArrayNonlinearity,
    Disturbance,
    Nonlinearity,
    section4_h,
    section4_h_array,
    zero_h,
)

__all__ = [
    "PHI",
    "Vec3",
    "Vec3Like",
    "Nonlinearity",
    "Disturbance",
    "ArrayNonlinearity",
    "ArrayDisturbance",
    "PlantParams",
    "PlantRows",
    "PlantOptions",
    "WheelFriction",
    "Payload",
    "Slope",
    "Plant",
    "PlantBank",
    "section4_h",
    "section4_h_array",
    "zero_h",
    "h_matrix",
    "h_matrix_inv",
    "h_rows",
    "h_times_rows",
    "h_t_times_rows",
    "h_inv_t_times_rows",
    "wheel_speeds",
    "velocity_from_wheel_speeds",
    "SensorNoise",
    "WheelSpeedNoise",
    "DelayLine",
]
