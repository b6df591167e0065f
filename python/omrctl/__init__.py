"""omrctl: adaptive fuzzy sliding-mode control with prescribed performance for
three-wheeled omnidirectional mobile robots.

The controller itself is the Rust crate ``omrctl-core``; this package exposes it
through the compiled module ``omrctl._omrctl``::

    import omrctl
    p = omrctl.Params.paper(case=1)
    ctrl = omrctl.Controller(p)
    out = ctrl.step(t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)
    out.u  # wheel voltages, float64 array of shape (3,)

Symbols follow the paper: ``rho`` is the performance bound rho (15), ``switch`` the
smooth switch varrho (32), ``theta_a_hat`` / ``theta_b_hat`` the adapted estimates.
The closed-loop tools live in submodules: ``omrctl.plant`` (the robot, (11)),
``omrctl.references``, ``omrctl.sim`` (the closed loop and its hooks),
``omrctl.metrics``, ``omrctl.eval`` (the evaluation suite), ``omrctl.faults`` and
``omrctl.plots``.  The most used names are re-exported here:
``omrctl.simulate(controller, ...)`` runs the sampled closed loop and returns a
:class:`SimResult`.  ``omrctl.plots`` needs matplotlib (``pip install 'omrctl[plot]'``)
and is imported on demand.
"""

from ._deprecated import register as _register_deprecated
from ._omrctl import (
    GRAVITY,
    NB,
    PAPER_SEED,
    RECOMMENDED_GRIP_MARGIN,
    BankOutput,
    ConcurrentUseError,
    Controller,
    ControllerBank,
    Estimator,
    EstimatorBank,
    EstimatorError,
    EstimatorOutput,
    EstimatorParams,
    EstimatorSnapshot,
    Output,
    ParamError,
    Params,
    RobotModel,
    Snapshot,
    StepError,
    __version__,
)
from .metrics import Metrics, compute_metrics
from .plant import Plant, PlantBank, PlantOptions, PlantParams
from .references import Circle, FigureEight, LineWithHeading
from .sim import SimResult, simulate

_register_deprecated()

__all__ = [
    "Circle",
    "FigureEight",
    "LineWithHeading",
    "Metrics",
    "Plant",
    "PlantBank",
    "PlantParams",
    "PlantOptions",
    "SimResult",
    "compute_metrics",
    "simulate",
    "GRAVITY",
    "NB",
    "PAPER_SEED",
    "RECOMMENDED_GRIP_MARGIN",
    "BankOutput",
    "ConcurrentUseError",
    "Controller",
    "ControllerBank",
    "Estimator",
    "EstimatorBank",
    "EstimatorError",
    "EstimatorOutput",
    "EstimatorParams",
    "EstimatorSnapshot",
    "Output",
    "ParamError",
    "Params",
    "RobotModel",
    "Snapshot",
    "StepError",
    "__version__",
]
