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
The closed-loop tools live in submodules: ``omrctl.world.plant`` (the robot, (11)),
``omrctl.world.references``, ``omrctl.loop`` (the closed loop and its hooks),
``omrctl.loop.metrics``, ``omrctl.studies.eval`` (the evaluation suite), ``omrctl.studies.faults`` and
``omrctl.view.plots``.  The most used names are re-exported here:
``omrctl.simulate(controller, ...)`` runs the sampled closed loop and returns a
:class:`SimResult`.  ``omrctl.view.plots`` needs matplotlib (``pip install 'omrctl[plot]'``)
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
from .loop import SimResult, simulate
from .loop.metrics import Metrics, compute_metrics
from .world.plant import Plant, PlantBank, PlantOptions, PlantParams
from .world.references import Circle, FigureEight, LineWithHeading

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
