"""The measurements and figures of docs/identify.md: ``python -m omrctl.studies.identify.study``.

1. **Spread over noise seeds.**  The paper's robot in MuJoCo plays a 10 s excitation
   from ``omrctl identify plan``; the engine's state is kept, and each seed draws the raw
   sensor signals of :func:`omrctl.loop.log.raw_sample` (encoder counters, gyro, pose fixes,
   with their noise) from it.  Each log is fitted with the weighed m and compared with the
   engine's equivalent constants (:func:`omrctl.world.mujoco.model.equivalent_params`).
2. **Ablation.**  Seed 0's log, at several encoder resolutions, fitted three ways: the
   fit's modulated integral (no derivative), the plain integral with end velocities (one
   derivative) and sample by sample with accelerations (two derivatives).
3. **Closed loop.**  The recommended preset built from each identified model, and from the
   true model, runs Case 1 on MuJoCo through the encoder-and-gyro sensor models.
4. **Grip.**  A profile planned for mu = 2 played on floors of mu = 0.2 ... 2: the slip
   onset and the estimate, with the constants fitted in item 1.

Writes ``study.json`` and the figures into ``--out`` (default ``docs/identify``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._omrctl import Controller, Params, RobotModel
from ...core._typing import FloatArray
from ...core.defaults import PAPER_XI0, RATE_HZ, RUN_SECONDS
from ...loop import simulate
from ...loop.log import Log, Playback, SensorSpec, raw_sample
from ...loop.log.signals import h_rows, signals_of
from ...world.mujoco.model import ModelOptions, equivalent_params
from ...world.mujoco.plant import MujocoPlant
from ...world.plant import PlantParams
from ...world.sensors import EncoderOdometry, Gyro, WheelEncoders, as_noise_model
from ..mujoco_bench import machine
from .fit import NAMES, FitResult, fit
from .grip import estimate_grip
from .plan import PlanSpec, plan

__all__ = ["Truth", "closed_loop", "differentiated_fit", "excite", "grip_run", "main", "noisy_log", "spread"]

RATE = RATE_HZ


class Truth:
    """The engine's wheel angles and state at every control instant of a run (the
    closed loop's sensor hook; it passes the true state on)."""

    def __init__(self) -> None:
        self.angles: list[FloatArray] = []
        self.xi: list[FloatArray] = []
        self.xi_dot: list[FloatArray] = []

    def __call__(self, t: float, plant: Any) -> Any:
        self.angles.append(np.array(plant.bank.wheel_angles()[plant.row]))
        self.xi.append(np.array(plant.xi))
        self.xi_dot.append(np.array(plant.xi_dot))
        return plant.xi, plant.xi_dot


def excite(
    spec: PlanSpec, options: ModelOptions = ModelOptions(), planned_for: PlantParams | None = None
) -> tuple[Any, Truth]:
    """The plan of ``spec`` for the paper's robot (or ``planned_for``) played on MuJoCo."""
    robot = PlantParams()
    t, u, _ = plan(planned_for or robot, spec)
    truth = Truth()
    single = MujocoPlant(robot, options=options).single()
    res = simulate(
        Playback(t, u), plant=single, xi0=(0.0, 0.0, 0.0), duration=spec.duration, rate_hz=spec.rate_hz,
        sensor=truth, progress=False,
    )  # fmt: skip
    return res, truth


def noisy_log(res: Any, truth: Truth, seed: int, sensors: SensorSpec | None = None) -> Log:
    """The log seed ``seed`` of the sensor models reads from a recorded run."""
    rng = np.random.default_rng(seed)
    sensors = sensors or SensorSpec()
    counts, gyro, fix = [], [], []
    for k in range(res.t.size):
        c, g, f = raw_sample(sensors, rng, k, RATE, truth.angles[k], truth.xi[k], truth.xi_dot[k])
        counts.append(c)
        gyro.append(g)
        fix.append(f)
    return Log(
        t=res.t, u=res.u, counts=np.array(counts, dtype=np.int64), gyro=np.array(gyro),
        counts_per_rev=sensors.counts_per_rev, counter_bits=sensors.counter_bits, pose=np.array(fix),
    )  # fmt: skip


def _errors(values: dict[str, float], ref: PlantParams) -> dict[str, float]:
    truth = {"m": ref.m, "J": ref.J, **{f"a{i + 1}": ref.a[i] for i in range(3)}}
    truth.update({f"b{i + 1}": ref.b[i] for i in range(3)})
    return {k: 100.0 * (values[k] / truth[k] - 1.0) for k in truth}


def differentiated_fit(log: Log, r: float, l: float, m: float) -> dict[str, float]:
    """Ablation: (11) sample by sample, with accelerations from the encoders' angles
    differentiated twice (central differences over 10 ms), ordinary least squares."""
    sig = signals_of(log, r, l)
    h = sig.half
    acc = np.full_like(sig.xi_dot, np.nan)
    acc[h:-h] = (sig.xi_dot[2 * h :] - sig.xi_dot[: -2 * h]) / (log.t[2 * h :] - log.t[: -2 * h])[:, None]
    ok = np.isfinite(acc).all(axis=1) & np.isfinite(sig.omega).all(axis=1)
    hr = h_rows(sig.theta, l)[ok]
    u, om, a = log.u[ok], sig.omega[ok], acc[ok]
    A = np.zeros((a.shape[0], 3, 7))
    y = np.zeros((a.shape[0], 3))
    for c in range(3):
        A[:, c, 1:4] = hr[:, :, c] * u / r
        A[:, c, 4:7] = -hr[:, :, c] * om / r
    y[:, :2] = m * a[:, :2]
    A[:, 2, 0] = -a[:, 2]
    p, *_ = np.linalg.lstsq(A.reshape(-1, 7), y.reshape(-1), rcond=None)
    return {"m": m, **{n: float(v) for n, v in zip(NAMES, p, strict=True)}}


def _worst(errs: dict[str, float]) -> float:
    return max(abs(v) for k, v in errs.items() if k != "m")


def _ablation(res: Any, truth: Truth, eq: PlantParams, m: float) -> list[dict[str, float]]:
    rows = []
    for cpr in (8192, 1024, 256):
        log = noisy_log(res, truth, 0, SensorSpec(counts_per_rev=cpr))
        row = {"counts_per_rev": float(cpr)}
        for form in ("modulated", "endpoints"):
            fr = fit(log, r=0.05, l=0.4, m=m, bootstrap=0, form=form)
            row[form] = _worst(_errors({"m": m, **fr.values()}, eq))
        row["differentiated"] = _worst(_errors(differentiated_fit(log, 0.05, 0.4, m), eq))
        rows.append(row)
    return rows


def spread(seeds: int, spec: PlanSpec, m_weighed: float) -> tuple[dict[str, Any], list[FitResult], Log]:
    """Fits of ``seeds`` noisy logs of one MuJoCo excitation (item 1 and 2)."""
    res, truth = excite(spec)
    eq = equivalent_params(PlantParams())
    fits, errs, ratio_errs = [], [], []
    first: Log | None = None
    for s in range(seeds):
        log = noisy_log(res, truth, s)
        first = first or log
        fr = fit(log, r=0.05, l=0.4, m=m_weighed)
        fits.append(fr)
        vals = {"m": m_weighed, **fr.values()}
        errs.append(_errors(vals, eq))
        scaled = {k: v * eq.m / m_weighed for k, v in vals.items()}
        ratio_errs.append({k: e for k, e in _errors(scaled, eq).items() if k != "m"})
    assert first is not None

    def summary(rows: list[dict[str, float]]) -> dict[str, dict[str, float]]:
        return {
            k: {"median": float(np.median([r[k] for r in rows])), "max_abs": float(max(abs(r[k]) for r in rows))}
            for k in rows[0]
        }

    out = {
        "equivalent": {"m": eq.m, "J": eq.J, "a": list(eq.a), "b": list(eq.b)},
        "m_weighed": m_weighed,
        "error_pct": summary(errs),
        "ratio_error_pct": summary(ratio_errs),
        "resolution_ablation": _ablation(res, truth, eq, m_weighed),
        "per_seed_error_pct": errs,
        "cond": [f.cond for f in fits],
        "ci_covers_equivalent": {
            n: sum(int(f.ci[n][0] <= v <= f.ci[n][1]) for f in fits)
            for n, v in zip(NAMES, (eq.J, *eq.a, *eq.b), strict=True)
        },
        "excitation": {
            "max_abs_u": float(np.abs(res.u).max()),
            "max_radius": float(np.hypot(*np.array(truth.xi)[:, :2].T).max()),
        },
    }
    return out, fits, first


def _model(p: PlantParams) -> Any:
    return RobotModel.from_dict({"m": p.m, "J": p.J, "r": p.r, "l": p.l, "a": list(p.a), "b": list(p.b)})


def _closed(model: Any, seconds: float, label: str) -> Any:
    bank = MujocoPlant(PlantParams())
    sensor = EncoderOdometry(encoders=WheelEncoders(8192), gyro=Gyro(seed=1), position="true")
    ctrl = Controller(Params.recommended(1, model))
    return simulate(
        ctrl, plant=bank.single(), xi0=PAPER_XI0, duration=seconds, noise=as_noise_model(sensor, bank),
        progress=False, label=label,
    )  # fmt: skip


def closed_loop(fits: Sequence[FitResult], seconds: float) -> tuple[dict[str, Any], dict[str, Any]]:
    """Case 1 on MuJoCo with the preset of the true model and of each identified one."""
    runs = {"true model": _closed(RobotModel.paper(), seconds, "preset of the true model")}
    rows = []
    base = max(runs["true model"].metrics.tail_max_abs_e)
    for i, fr in enumerate(fits):
        res = _closed(_model(fr.robot), seconds, f"preset of the identified model (seed {i})")
        if i == 0:
            runs["identified"] = res
        tail = max(res.metrics.tail_max_abs_e)
        rows.append(
            {
                "seed": i,
                "funnel_held": bool(res.completed and res.metrics.funnel_held),
                "tail": tail,
                "ratio": tail / base,
            }
        )
    t = runs["true model"]
    return {
        "true": {"funnel_held": bool(t.completed and t.metrics.funnel_held), "tail": base},
        "identified": rows,
        "all_held": all(r["funnel_held"] for r in rows),
        "max_ratio": max(r["ratio"] for r in rows),
    }, runs


def grip_run(mu_floor: float, spec: PlanSpec, clean: PlantParams) -> dict[str, Any]:
    """A plan made for a grippy floor (``spec.mu``) played on a floor of ``mu_floor``; the
    grip estimated with the constants ``clean`` of a fit to a log without slip."""
    res, truth = excite(spec, ModelOptions(mu=mu_floor))
    log = noisy_log(res, truth, 0)
    g = estimate_grip(log, signals_of(log, 0.05, 0.4), clean)
    return {"mu_floor": mu_floor, "mu_planned": spec.mu, "slipped": g.slipped, "onset_s": g.onset, "mu_estimate": g.mu}


def _figures(out: Path, fits: Sequence[FitResult], log: Log, sp: dict[str, Any], runs: dict[str, Any]) -> list[Path]:
    from ...view._plotting import new_figure, save_figure
    from .figures import plot_fit

    assert fits[0].signals is not None
    paths = [
        plot_fit(
            log,
            fits[0].signals,
            fits[0].robot,
            out / "fit.png",
            title="MuJoCo, seed 0: identified model against the log",
        )
    ]
    fig = new_figure(7.5, 3.6)
    ax = fig.add_subplot(1, 1, 1)
    names = list(sp["per_seed_error_pct"][0])
    for j, n in enumerate(names):
        vals = [r[n] for r in sp["per_seed_error_pct"]]
        ax.plot(np.full(len(vals), j) + np.linspace(-0.15, 0.15, len(vals)), vals, "o", ms=3)
    ax.axhspan(-5, 5, color="0.9", zorder=0, label="target ±5 %")
    ax.set_xticks(range(len(names)), names)
    ax.set_ylabel("error vs equivalent constants [%]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{len(sp['per_seed_error_pct'])} noise seeds, m weighed = {sp['m_weighed']:g} kg")
    paths.append(save_figure(fig, out / "spread.png", 110))
    fig = new_figure(7.5, 6.5)
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        for res in runs.values():
            ax.semilogy(res.t, np.abs(res.tracking_error[:, i]), lw=0.9, label=res.label)
        first = next(iter(runs.values()))
        ax.semilogy(first.t, first.rho[:, i], "k--", lw=0.9, label=r"$\rho_i$")
        ax.set_ylabel(f"$|e_{i + 1}|$")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time $t$ [s]")
    fig.suptitle("Case 1 on MuJoCo, encoders + gyro, position external")
    paths.append(save_figure(fig, out / "closed_loop.png", 110))
    return paths


def _print(report: dict[str, Any]) -> None:
    sp, cl = report["spread"], report["closed_loop"]
    for k, e in sp["error_pct"].items():
        r = sp["ratio_error_pct"].get(k)
        ratio = f"  ratio to m: max |.| {r['max_abs']:5.2f} %" if r else ""
        print(f"{k:3s} median {e['median']:+6.2f} %  max |.| {e['max_abs']:5.2f} %{ratio}")
    for row in sp["resolution_ablation"]:
        print(
            f"{row['counts_per_rev']:6.0f} counts/rev: worst error modulated {row['modulated']:5.2f} %, "
            f"endpoints {row['endpoints']:5.2f} %, differentiated {row['differentiated']:5.2f} %"
        )
    print(f"closed loop: true-model preset tail {cl['true']['tail'] * 1e3:.2f} mm, held {cl['true']['funnel_held']}")
    print(f"identified presets: all held {cl['all_held']}, largest tail ratio {cl['max_ratio']:.3f}")
    for g in report["grip"]:
        print(f"grip: floor mu {g['mu_floor']:g}: slipped {g['slipped']} at {g['onset_s']}, mu {g['mu_estimate']:.3g}")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m omrctl.studies.identify.study", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/identify")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument(
        "--seconds", type=float, default=RUN_SECONDS, help=f"closed-loop run length (default {RUN_SECONDS:g})"
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    sp, fits, log = spread(args.seeds, PlanSpec(), 10.0)
    print(f"spread done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    cl, runs = closed_loop(fits, args.seconds)
    print(f"closed loop done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    grip = [grip_run(mu, PlanSpec(mu=2.0, radius=3.0), fits[0].robot) for mu in (0.2, 0.3, 0.5, 1.0, 2.0)]
    report = {"machine": machine(), "wall_s": time.perf_counter() - t0, "spread": sp, "closed_loop": cl, "grip": grip}
    paths = _figures(out, fits, log, sp, runs)
    (out / "study.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    _print(report)
    print("wrote " + ", ".join(str(p) for p in [*paths, out / "study.json"]))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
