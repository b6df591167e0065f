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
The closed-loop tools live in submodules (``omrctl.plant``, ``omrctl.references``,
``omrctl.simulate``, ``omrctl.metrics``, ``omrctl.plots``), imported on demand.
"""

from ._omrctl import (
    NB,
    PAPER_SEED,
    BankOutput,
    Controller,
    ControllerBank,
    Output,
    ParamError,
    Params,
    Snapshot,
    StepError,
    __version__,
)

__all__ = [
    "NB",
    "PAPER_SEED",
    "BankOutput",
    "Controller",
    "ControllerBank",
    "Output",
    "ParamError",
    "Params",
    "Snapshot",
    "StepError",
    "__version__",
]
