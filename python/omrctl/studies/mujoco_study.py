"""The measurements and figures of docs/mujoco.md: ``python -m omrctl.studies.mujoco_study``.

Each function measures one modelling fact on the MuJoCo plant and returns plain
numbers; :func:`main` runs them all, writes the figures and ``study.json`` into
``--out`` (default ``docs/mujoco``) and prints a summary.  ``--quick`` shortens the
closed-loop runs (a smoke test, not the documented figures).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._omrctl import Controller, Params
from ..core.defaults import PAPER_XI0, RATE_HZ, RUN_SECONDS
from ..loop import SimResult, simulate
from ..loop.baselines import PID, PIDGains
from ..view.animate import animate, symlog_axis
from ..world import references
from ..world.mujoco import require_mujoco
from ..world.mujoco.model import ModelOptions, _axle_height, equivalent_params, mass_properties, roller_geometry
from ..world.mujoco.plant import MujocoPlant, SingleRobot
from ..world.plant import Plant, PlantBank, PlantParams
from ..world.sensors import Delayed, EncoderOdometry, Gyro, Sensor, WheelEncoders, as_noise_model
from .mujoco_bench import machine

mujoco = require_mujoco()  # after omrctl.world.mujoco has chosen the GL backend

__all__ = [
    "closed_loop",
    "contact_softness",
    "light_rollers",
    "main",
    "open_loop_response",
    "roller_profiles",
    "timestep_convergence",
    "traction",
]

FloatArray = npt.NDArray[np.float64]
XI0 = PAPER_XI0
PERIOD = 1.0 / RATE_HZ
"""The control period of these runs (s): one step of the default rate."""
PATTERNS = 2.0 * np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0], [2, -1, -1], [1, 1, 1], [3, -2, 1]], float)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


# --------------------------------------------------------------------------- rollers


def _bob(options: ModelOptions, seconds: float = 1.5) -> dict[str, float]:
    """Chassis height while rolling straight along x at about 0.2 m/s: its swing [m]."""
    plant = MujocoPlant(options=options)
    plant.reset((0.0, 0.0, 0.0))
    # wheel 1 idles, wheels 2 and 3 turn at -+0.866 v / r; steady at u = b omega / a
    omega = 0.866 * 0.2 / 0.05
    u = (0.0, -0.05 * omega, 0.05 * omega)
    z, slip = [], []
    for k in range(int(seconds / PERIOD)):
        plant.advance(u, PERIOD)
        if k * PERIOD > 0.5:
            z.append(float(plant.data().qpos[2]))
            slip.append(float(np.abs(plant.slip()).max()))
    za = np.array(z)
    return {
        "height_swing_m": float(za.max() - za.min()),
        "max_slip_m_s": float(max(slip)),
        "speed_m_s": float(np.hypot(*plant.xi_dot[0, :2])),
    }


def roller_profiles(out: Path | None = None) -> dict[str, Any]:
    """Axle height over a flat floor through one roller's share of a turn, for the
    fitted ellipsoids, ellipsoids matching the circle's curvature at the middle, and
    spheres; and the chassis height swing MuJoCo shows when rolling."""
    r, n = 0.05, 8
    fit = roller_geometry(r, n)
    sph = roller_geometry(r, n, shape="sphere")
    half = math.pi / n
    psi = np.linspace(-half, half, 401)
    curves = {
        "ellipsoid, minimax fit": _axle_height(fit.semi_major, fit.semi_minor, fit.centre_distance, psi) - r,
        "ellipsoid, A = sqrt(r B)": _axle_height(
            math.sqrt(r * fit.semi_minor), fit.semi_minor, fit.centre_distance, psi
        )
        - r,
        "sphere, radius B": _axle_height(sph.semi_minor, sph.semi_minor, sph.centre_distance, psi) - r,
    }
    if out is not None:
        fig = _figure(6.5, 3.6)
        ax = fig.add_subplot(1, 1, 1)
        for name, dev in curves.items():
            ax.plot(np.degrees(psi), dev * 1e3, label=f"{name} (max {np.abs(dev).max() * 1e3:.3f} mm)")
        symlog_axis(ax, 0.01, 3.0)
        ax.set_xlabel("wheel angle within one roller's share [deg]")
        ax.set_ylabel("axle height - r [mm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="lower center")
        ax.set_title(f"Rolling surface of {n} rollers against the wheel circle, r = {r * 1e3:g} mm")
        fig.savefig(out / "roller_profile.png", dpi=110)
    return {
        "semi_axes_mm": [fit.semi_major * 1e3, fit.semi_minor * 1e3],
        "centre_distance_mm": fit.centre_distance * 1e3,
        "max_deviation_mm": {k: float(np.abs(v).max() * 1e3) for k, v in curves.items()},
        "rolling_ellipsoid": _bob(ModelOptions()),
        "rolling_sphere": _bob(ModelOptions(roller_shape="sphere")),
    }


# --------------------------------------------------------------------------- contacts


def contact_softness(
    out: Path | None = None, timeconsts: Sequence[float] = (0.02, 0.01, 0.005, 0.003, 0.002, 0.001)
) -> dict[str, Any]:
    """Steady spin under 1 V on every wheel (free speed a u / b = 20 rad/s, theta_dot =
    2.5 rad/s) and resting penetration, against the contact time constant."""
    rows = []
    for tc in timeconsts:
        plant = MujocoPlant(options=ModelOptions(contact_timeconst=tc))
        rest = 0.05 - plant._rows[0].rest_z
        plant.reset(XI0)
        for _ in range(1500):
            plant.advance((1.0, 1.0, 1.0), PERIOD)
        ratio = float(plant.xi_dot[0, 2] / 2.5)
        # rolling resistance per wheel from the torque balance a u - b omega = r F
        omega = plant.wheel_speeds()[0]
        force = (np.array([0.2, 0.3, 0.4]) * 1.0 - np.array([0.01, 0.015, 0.02]) * omega) / 0.05
        rows.append(
            {
                "timeconst_s": tc,
                "speed_ratio": ratio,
                "penetration_mm": rest * 1e3,
                "rolling_resistance_N": float(force.mean()),
                "contacts": int(plant.data().ncon),
            }
        )
    if out is not None:
        fig = _figure(6.5, 3.4)
        ax = fig.add_subplot(1, 1, 1)
        tcs = [row["timeconst_s"] * 1e3 for row in rows]
        ax.semilogx(tcs, [row["speed_ratio"] for row in rows], "o-", label="steady speed / free speed")
        ax.set_xlabel("contact time constant [ms]")
        ax.set_ylabel("steady speed ratio [-]")
        ax.grid(True, which="both", alpha=0.3)
        ax2 = ax.twinx()
        ax2.semilogx(tcs, [row["penetration_mm"] for row in rows], "s--", color="tab:red", label="penetration at rest")
        ax2.set_ylabel("penetration at rest [mm]", color="tab:red")
        ax.set_title("Soft contacts act as rolling resistance (1 V on every wheel)")
        fig.legend(loc="lower left", bbox_to_anchor=(0.1, 0.2), fontsize=8)
        fig.savefig(out / "contact_softness.png", dpi=110)
    return {"rows": rows}


def light_rollers(timeconsts: Sequence[float] = (0.02, 0.002)) -> dict[str, Any]:
    """Steady spin under 1 V on every wheel with 15 g and 1.5 g rollers (same wheel
    mass), at MuJoCo's default contact time constant and the model's."""
    rows = []
    for tc in timeconsts:
        for mass in (0.015, 0.0015):
            plant = MujocoPlant(options=ModelOptions(contact_timeconst=tc, roller_mass=mass))
            plant.reset(XI0)
            for _ in range(1500):
                plant.advance((1.0, 1.0, 1.0), PERIOD)
            rows.append({"timeconst_s": tc, "roller_mass_kg": mass, "speed_ratio": float(plant.xi_dot[0, 2] / 2.5)})
    return {"rows": rows}


# --------------------------------------------------------------------------- open loop


def open_loop_response(seconds: float = 0.5) -> dict[str, Any]:
    """Displacement from rest under fixed voltages: MuJoCo against plant (11) (h = 0)
    with and without the wheels' spin inertia (:func:`equivalent_params`)."""
    n = len(PATTERNS)
    mj = MujocoPlant(n=n)
    eq = PlantBank(equivalent_params(PlantParams()), n=n, h=None)
    bare = PlantBank(PlantParams(), n=n, h=None)
    for p in (mj, eq, bare):
        p.reset(XI0)
        for _ in range(round(seconds / PERIOD)):
            p.advance(PATTERNS, PERIOD)
    d = {k: v.xi - np.asarray(XI0) for k, v in (("mj", mj), ("eq", eq), ("bare", bare))}

    def ratio(moved: FloatArray, ref: FloatArray) -> float:
        return float(moved @ ref / (ref @ ref))

    rows = []
    for i in range(n):
        rows.append(
            {
                "u": PATTERNS[i].tolist(),
                "response_vs_11": ratio(d["mj"][i], d["bare"][i]),
                "response_vs_11_with_wheel_inertia": ratio(d["mj"][i], d["eq"][i]),
                "rel_error_vs_11_with_wheel_inertia": float(
                    np.linalg.norm(d["mj"][i] - d["eq"][i]) / np.linalg.norm(d["eq"][i])
                ),
            }
        )
    mp = mass_properties(PlantParams())
    eqp = equivalent_params(PlantParams())
    return {
        "seconds": seconds,
        "rows": rows,
        "wheel_spin_inertia": mp.wheel_spin_inertia,
        "m_eff": eqp.m,
        "J_eff": eqp.J,
    }


# --------------------------------------------------------------------------- traction


def _wheel_normal_forces(plant: MujocoPlant) -> FloatArray:
    """Floor normal force on each wheel's rollers [N] (row 0)."""
    model, data = plant.model(), plant.data()
    forces = np.zeros(3)
    frame = np.zeros(6)
    for c in range(data.ncon):
        con = data.contact[c]
        for g in (con.geom1, con.geom2):
            name = model.geom(g).name
            if name.startswith("wheel") and "_roller" in name:
                mujoco.mj_contactForce(model, data, c, frame)
                forces[int(name[5]) - 1] += frame[0]
    return forces


def _spins(wheel: int, volts: float, mu: float = 1.0, seconds: float = 0.1) -> float:
    """Slip ratio of one wheel driven alone from rest."""
    plant = MujocoPlant(options=ModelOptions(mu=mu))
    plant.reset(XI0)
    u = np.zeros(3)
    u[wheel] = volts
    slip = rim = 0.0
    for _ in range(int(seconds / PERIOD)):
        plant.advance(u, PERIOD)
        slip += abs(float(plant.slip()[0, wheel]))
        rim += 0.05 * abs(float(plant.wheel_speeds()[0, wheel]))
    return slip / rim if rim > 0 else 0.0


def traction(mu: float = 1.0) -> dict[str, Any]:
    """Normal load, grip and stall force per wheel, and the voltage at which a wheel
    driven alone from rest starts to spin (slip > 10 % of its rim travel in 0.1 s),
    found by bisection, against mu N r / a_i."""
    p = PlantParams()
    rest = MujocoPlant()
    for _ in range(100):
        rest.advance((0.0, 0.0, 0.0), PERIOD)
    normal = _wheel_normal_forces(rest)
    rows = []
    for i in range(3):
        lo, hi = 0.5, 12.0
        onset: float | None
        if _spins(i, hi, mu) < 0.1:
            onset = None  # does not spin even at 12 V
        else:
            for _ in range(7):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if _spins(i, mid, mu) >= 0.1 else (mid, hi)
            onset = 0.5 * (lo + hi)
        rows.append(
            {
                "wheel": i + 1,
                "normal_N": float(normal[i]),
                "grip_N": float(mu * normal[i]),
                "stall_force_12V_N": float(p.a[i] * 12.0 / p.r),
                "predicted_onset_V": float(mu * normal[i] * p.r / p.a[i]),
                "measured_onset_V": onset,
            }
        )
    return {"mu": mu, "weight_N": float(p.m * 9.81), "rows": rows}


# --------------------------------------------------------------------------- timestep


def timestep_convergence(seconds: float = 0.5) -> dict[str, Any]:
    """Pose after ``seconds`` of three voltage patterns, against the finest step, and
    the wall time per simulated second."""
    u = PATTERNS[[0, 4, 6]] / 2.0
    steps = (1e-3, 5e-4, 2.5e-4, 1.25e-4, 3.125e-5)
    finals, walls = {}, {}
    for h in steps:
        plant = MujocoPlant(n=3, options=ModelOptions(timestep=h))
        plant.reset(XI0)
        t0 = time.perf_counter()
        for _ in range(round(seconds / PERIOD)):
            plant.advance(u, PERIOD)
        walls[h] = (time.perf_counter() - t0) / (3 * seconds)
        finals[h] = plant.xi.copy()
    ref = finals[steps[-1]]
    return {
        "seconds": seconds,
        "reference_step_s": steps[-1],
        "rows": [
            {"step_s": h, "max_pose_error": float(np.abs(finals[h] - ref).max()), "wall_per_sim_s": walls[h]}
            for h in steps[:-1]
        ],
    }


# --------------------------------------------------------------------------- closed loop


def _metrics(res: SimResult, slips: Sequence[FloatArray] | None) -> dict[str, Any]:
    m = res.metrics
    out: dict[str, Any] = {
        "funnel_held": bool(m.funnel_held),
        "max_ratio": [float(v) for v in m.max_ratio],
        "tail_max_abs_e": [float(v) for v in m.tail_max_abs_e],
        "iae": float(sum(m.iae)),
        "energy": float(m.control_energy),
        "tail_chattering": float(max(m.tail_chattering_index)),
        "max_abs_u": float(max(m.max_abs_u)),
    }
    if slips:
        s = np.abs(np.asarray(slips)).max(axis=1)
        dt = 1.0 / res.rate_hz
        out["max_slip_m_s"] = float(s.max())
        out["spin_time_s"] = float((s > 0.05).sum() * dt)
    return out


def _loop(controller: Any, plant: Any, seconds: float, noise: Any = None, label: str = "") -> SimResult:
    return simulate(controller, plant=plant, xi0=XI0, duration=seconds, noise=noise, progress=False, label=label)


def _mj(options: ModelOptions = ModelOptions(), record_every: float | None = None) -> tuple[MujocoPlant, SingleRobot]:
    bank = MujocoPlant(options=options, record_every=record_every)
    return bank, bank.single(record_slip=True)


def closed_loop(
    seconds: float = RUN_SECONDS,
) -> tuple[dict[str, Any], dict[str, SimResult], dict[str, list[FloatArray]]]:
    """Paper Cases 1 and 2 and the tuned PID on plant (11) and on MuJoCo; then Case 1
    and the PID on MuJoCo variants (friction, lag, gear friction, slope, payload,
    sphere rollers) and Case 1 through the sensor models."""

    def paper(case: int) -> Any:
        return Controller(Params.paper(case))

    def pid() -> Any:
        return PID(PIDGains.from_bandwidth(12.7))

    def slow_pid() -> Any:
        return PID(PIDGains.from_bandwidth(6.0))

    table: dict[str, Any] = {}
    runs: dict[str, SimResult] = {}
    slips: dict[str, list[FloatArray]] = {}

    def add(name: str, make: Callable[[], Any], options: ModelOptions | None, noise: Sensor | None = None) -> None:
        _say(f"  {name}")
        t0 = time.perf_counter()
        if options is None:
            res = _loop(make(), Plant(), seconds, label=name)
            table[name] = _metrics(res, None)
        else:
            bank, single = _mj(options)
            model = as_noise_model(noise, bank) if noise is not None else None
            res = _loop(make(), single, seconds, noise=model, label=name)
            table[name] = _metrics(res, single.slips)
            slips[name] = single.slips
        table[name]["wall_s"] = time.perf_counter() - t0
        runs[name] = res

    base = ModelOptions()
    add("Case 1, plant (11)", lambda: paper(1), None)
    add("Case 1, MuJoCo", lambda: paper(1), base)
    add("Case 2, plant (11)", lambda: paper(2), None)
    add("Case 2, MuJoCo", lambda: paper(2), base)
    add("PID, plant (11)", pid, None)
    add("PID, MuJoCo", pid, base)
    add("PID detuned to 6 rad/s, plant (11)", slow_pid, None)
    add("PID detuned to 6 rad/s, MuJoCo", slow_pid, base)
    variants = {
        "mu = 0.5": ModelOptions(mu=0.5),
        "mu = 0.8": ModelOptions(mu=0.8),
        "mu = 4": ModelOptions(mu=4.0),
        "motor lag 2 ms": ModelOptions(motor_lag=0.002),
        "gear friction 0.02 N m": ModelOptions(gear_friction=0.02),
        "slope 3 deg": ModelOptions(slope=math.radians(3.0)),
        "payload 2 kg at (0.1, 0, 0.1) m": ModelOptions(payload_mass=2.0, payload_offset=(0.1, 0.0, 0.1)),
        "sphere rollers": ModelOptions(roller_shape="sphere"),
        "geared motor, armature 0.01 kg m^2": ModelOptions(armature=0.01),
    }
    for name, opt in variants.items():
        add(f"Case 1, MuJoCo, {name}", lambda: paper(1), opt)
        add(f"PID, MuJoCo, {name}", pid, opt)

    def enc(window: int = 1) -> EncoderOdometry:
        return EncoderOdometry(encoders=WheelEncoders(8192, window=window), gyro=Gyro(seed=1), position="true")

    sensors: dict[str, Callable[[], Sensor]] = {
        "true state, one sample late": lambda: Delayed(1),
        "encoders 8192/rev + gyro, position external": enc,
        "encoders 8192/rev + gyro, odometry": lambda: EncoderOdometry(gyro=Gyro(seed=1)),
        "encoders 8192/rev + gyro, position external, one sample late": lambda: Delayed(1, enc()),
        "encoders 8192/rev over 3 samples + gyro, position external": lambda: enc(3),
    }
    for name, make_sensor in sensors.items():
        add(f"Case 1, MuJoCo, {name}", lambda: paper(1), base, make_sensor())
    return table, runs, slips


def _traction_figure(runs: dict[str, SimResult], slips: dict[str, list[FloatArray]], out: Path) -> None:
    fig = _figure(7.5, 5.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    colours = {"PID, plant (11)": "tab:green", "PID, MuJoCo": "tab:red", "PID, MuJoCo, mu = 4": "tab:blue"}
    for name, colour in colours.items():
        res = runs[name]
        keep = res.t <= 3.0
        ax1.plot(res.t[keep], (np.abs(res.tracking_error) / res.rho)[keep, 2], color=colour, label=name)
        if name in slips:
            s = np.abs(np.asarray(slips[name])).max(axis=1)
            ax2.plot(res.t[1:][keep[1:]], s[keep[1:]], color=colour, lw=0.8, label=name)
    ax1.axhline(1.0, color="k", ls="--", lw=1.0, label="funnel wall")
    ax1.set_ylabel(r"$|e_3| / \rho_3$ (heading)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax2.set_ylabel("largest wheel slip [m/s]")
    ax2.set_xlabel("t [s]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle("The tuned PID (12.7 rad/s) asks for more than the tyres give (mu = 1)")
    fig.savefig(out / "pid_traction.png", dpi=110)


def _case1_figure(runs: dict[str, SimResult], out: Path) -> None:
    fig = _figure(7.5, 6.0)
    axes = fig.subplots(4, 1, sharex=True)
    a = runs["Case 1, plant (11)"]
    b = runs["Case 1, MuJoCo"]
    labels = ("$e_1$ [m]", "$e_2$ [m]", "$e_3$ [rad]")
    for i in range(3):
        ax = axes[i]
        ax.fill_between(a.t, -a.rho[:, i], a.rho[:, i], color="0.88", lw=0, label=r"$\pm\rho_i$")
        ax.plot(a.t, a.tracking_error[:, i], lw=1.0, label="plant (11)")
        ax.plot(b.t, b.tracking_error[:, i], lw=1.0, label="MuJoCo")
        symlog_axis(ax, 1e-3, 0.6)
        ax.set_ylabel(labels[i])
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[3].plot(a.t, a.u[:, 2], lw=0.8, label="$u_3$, plant (11)")
    axes[3].plot(b.t, b.u[:, 2], lw=0.8, label="$u_3$, MuJoCo")
    axes[3].set_ylim(-1.0, 1.0)
    axes[3].set_ylabel("[V] (start at 12 V cut off)")
    axes[3].set_xlabel("t [s]")
    axes[3].grid(True, alpha=0.3)
    axes[3].legend(fontsize=8)
    fig.suptitle("Paper Case 1: plant (11) and MuJoCo")
    fig.savefig(out / "case1_errors.png", dpi=110)


def _animations(out: Path, seconds: float) -> dict[str, str]:
    """The README GIF (Case 1 on plant (11), top view), MuJoCo's rendered Case 1, and
    the PID leaving the funnel on MuJoCo (top view, half speed)."""
    from ..view.render import render_clip

    made: dict[str, str] = {}
    res = _loop(Controller(Params.paper(1)), Plant(), seconds, label="Paper Case 1 (plant (11))")
    made["case1.gif"] = str(animate(res, out / "case1.gif", fps=10.0, dpi=70, progress=False))
    bank, single = _mj(record_every=0.1)
    _loop(Controller(Params.paper(1)), single, seconds)
    ref = references.sample_reference(references.Circle(), np.linspace(0.0, 2 * math.pi / 0.4, 400))[0]
    try:
        made["case1_mujoco.gif"] = str(
            render_clip(bank, out / "case1_mujoco.gif", reference_xy=ref, width=400, height=280, progress=False)
        )
    except RuntimeError as exc:
        _say(f"  no MuJoCo clip: {exc}")
    bank, single = _mj()
    res = _loop(PID(PIDGains.from_bandwidth(12.7)), single, min(seconds, 4.0), label="Tuned PID on MuJoCo, mu = 1")
    made["pid_mujoco.gif"] = str(animate(res, out / "pid_mujoco.gif", fps=10.0, speed=0.5, dpi=70, progress=False))
    return made


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m omrctl.studies.mujoco_study", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--out", default="docs/mujoco", help="directory for the figures and study.json (default docs/mujoco)"
    )
    ap.add_argument("--quick", action="store_true", help="2 s closed-loop runs (a smoke test)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seconds = 2.0 if args.quick else RUN_SECONDS
    t0 = time.perf_counter()
    report: dict[str, Any] = {"machine": machine(), "mujoco": str(mujoco.__version__), "closed_loop_seconds": seconds}
    _say("rollers")
    report["rollers"] = roller_profiles(out)
    _say("contact softness")
    report["contact_softness"] = contact_softness(out)
    report["light_rollers"] = light_rollers()
    _say("open loop")
    report["open_loop"] = open_loop_response()
    _say("traction")
    report["traction"] = traction()
    _say("time step")
    report["timestep"] = timestep_convergence()
    _say("closed loop")
    table, runs, slips = closed_loop(seconds)
    report["closed_loop"] = table
    _traction_figure(runs, slips, out)
    _case1_figure(runs, out)
    _say("animations")
    report["animations"] = _animations(out, seconds)
    report["wall_time_s"] = time.perf_counter() - t0
    (out / "study.json").write_text(json.dumps(report, indent=2, allow_nan=False, default=float) + "\n")
    for name, row in table.items():
        slip = f"  slip max {row['max_slip_m_s']:.2f} m/s, {row['spin_time_s']:.2f} s" if "max_slip_m_s" in row else ""
        print(
            f"{name:<62} held {row['funnel_held']!s:<5} max e/rho {max(row['max_ratio']):6.3f} "
            f"tail {max(row['tail_max_abs_e']) * 1e3:7.2f} mm  chatter {row['tail_chattering']:6.2f} V/s{slip}"
        )
    print(f"wrote {out}/study.json and the figures in {report['wall_time_s']:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
