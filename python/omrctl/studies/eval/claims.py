"""The generated prose of the report: the paper's claims measured for each preset, and
where the paper preset breaks.  Every number in it comes from the jobs of the ``main``, ``sweep``
and ``push`` groups."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from ...core._typing import FloatArray
from .jobs import ControllerRuns, JobResult
from .runner import Evaluation, push_force
from .spec import SCENARIOS, conditions
from .stats import main_jobs, median, pooled, pooled_metric, pooled_ratio, summarise, tie_split
from .tables import fmt, med, pct, ratio, success_gaps

__all__ = ["claims", "breaks"]


PRESET_LABEL = {"paper": "paper preset", "recommended": "recommended preset"}


def _funnel_and_tracking(ev: Evaluation, key: str) -> str:
    """Claim (i) for one preset: the funnel, the tail error per scenario, the baselines."""
    und = main_jobs(ev, undisturbed=True)
    s, _, n = pooled(und, key)
    worst = pooled_metric(und, key, "max_ratio")
    per_sc = []
    for sc in ev.config.scenarios:
        tail = median(pooled_metric([jr for jr in und if jr.job.scenario == sc], key, "tail_max_e"))
        per_sc.append(f"{SCENARIOS[sc].label} {fmt(tail)} (ρ∞ = {float(min(SCENARIOS[sc].funnel.rho_inf)):g})")
    r_pid = median(pooled_ratio(und, key, "pid", "iae"))
    r_ct = median(pooled_ratio(und, key, "ct", "iae"))
    r_tail = median(pooled_ratio(und, key, "pid", "tail_max_e"))
    r_energy = median(pooled_ratio(und, key, "pid", "energy"))
    text = (
        f"The **{PRESET_LABEL[key]}** held the funnel in {s} of {n} undisturbed Monte Carlo runs (exact and "
        f"±30 % plant, all scenarios; worst max |e|/ρ {fmt(float(np.max(worst)) if worst.size else math.nan)}, "
        f"set by the start, |e(0)| < 0.95 ρ₀). Median tail error (last {ev.config.tail_window:g} s): "
        + "; ".join(per_sc)
        + ". "
    )
    if not math.isnan(r_pid):
        behind = r_pid > 1.05
        text += (
            f"Paired run for run, its IAE is a median {ratio(r_pid)}× the tuned PID's and {ratio(r_ct)}× computed "
            f"torque's, its tail error {ratio(r_tail)}× the PID's, and its control energy {ratio(r_energy)}× the "
            "PID's" + (": as tracking, it is behind the baselines." if behind else ".")
        )
    return text


def _claim_i(ev: Evaluation) -> str:
    """Claim (i) tracking inside the prescribed funnel, for both presets."""
    und = main_jobs(ev, undisturbed=True)
    dis = main_jobs(ev, undisturbed=False)
    conds = conditions(ev.config.duration)
    held = {k: pooled(und, k) for k in PRESET_LABEL}
    lost = [f"{PRESET_LABEL[k]} {n - s} of {n}" for k, (s, _, n) in held.items() if s < n]
    verdict = (
        "**Supported for the funnel, with both presets**"
        if not lost and all(n for _, _, n in held.values())
        else "**Not supported**: the funnel was lost in undisturbed runs (" + "; ".join(lost) + ")"
    )
    dist = []
    for key in ("push", "sat6", "noise", "delay"):
        jobs = [jr for jr in dis if jr.job.condition.key == key]
        if jobs:
            cells = []
            for k in PRESET_LABEL:
                ds, dc, dn = pooled(jobs, k)
                cells.append(f"{k} {pct(ds, dn)}" + (f" ({dn - dc} failed)" if dn - dc else ""))
            dist.append(f"{conds[key].label}: " + ", ".join(cells))
    text = f"**(i) Accurate tracking inside the prescribed funnel.** {verdict}. " + " ".join(
        _funnel_and_tracking(ev, k).strip() for k in PRESET_LABEL
    )
    if dist:
        text += " Funnel held under disturbances (all scenarios pooled): " + "; ".join(dist) + "."
    return text


def _ratio_verdict(mi: float, mt: float, better: str) -> str:
    """Supported / contradicted / no difference from the median IAE and tail ratios
    (variant without the feature over the preset with it)."""
    if math.isnan(mi):
        return "not measured"
    if mi > 1.05 or mt > 1.05:
        return f"supported: {better}"
    if mi < 0.95 or mt < 0.95:
        return "contradicted: the variant without it tracks better"
    return "no measurable difference"


def paper_mechanism(ev: Evaluation) -> tuple[float, float, str]:
    """Why the paper preset's estimates cannot reach the wheels, from the undisturbed runs:
    the median share of steps on which the b_max cap bound, the median share of time
    with ϱ > 0.5, and the sentence that says what follows from them."""
    und = main_jobs(ev, undisturbed=True)
    cap = median(pooled_metric(und, "paper", "cap_share"))
    cap_min = pooled_metric(und, "paper", "cap_share")
    q = median(pooled_metric(und, "paper", "switch_share"))
    if math.isnan(cap):
        return cap, q, ""
    text = (
        f"With the paper preset the b_max cap (D4) bound on a median {fmt(100 * cap, 4)} % of the steps "
        f"(fewest in a run: {fmt(100 * float(np.min(cap_min)), 4)} %), and ϱ > 0.5 for a median "
        f"{fmt(100 * q, 3)} % of the time. "
    )
    if cap >= 0.99:
        text += (
            "So u_s = −K_cap H G⁻¹ s is a fixed linear law: the robust term |G⁻¹(η̂ + ψ)|/max(|s|, φ) of (31), "
            "and with it η̂, never reaches u through u_s. "
        )
    if q <= 0.05:
        text += "And with ϱ ≈ 0 the adaptive share ϱ u_a, the other path of B̂ and η̂ to the wheels, is not used. "
    return cap, q, text


def _rec_mechanism(ev: Evaluation) -> str:
    """The recommended preset's share of time with ϱ > 0.5 after t = 1 s, undisturbed and
    on the harder plants."""
    und = pooled_metric(main_jobs(ev, undisturbed=True), "recommended", "late_switch_share")
    if not und.size:
        return ""
    hard = pooled_metric(ev.group("plant"), "recommended", "late_switch_share")
    q = median(und)
    text = (
        f"With the recommended preset ϱ > 0.5 for a median {fmt(100 * q, 4)} % of the time after t = 1 s in the "
        f"undisturbed runs (least in a run: {fmt(100 * float(np.min(und)), 3)} %)"
        + (f" and {fmt(100 * median(hard), 3)} % on the harder plants" if hard.size else "")
    )
    if q > 0.5:
        return text + ", so u ≈ u_a = −B̂⁻¹(k_s G s + η̂ + ψ): B̂ and η̂ are in use. "
    return text + ". "


def _ablation(ev: Evaluation, jobs: list[JobResult], without: str, preset: str) -> tuple[float, float, str]:
    """Median paired IAE and tail ratios ``without / preset`` and a sentence."""
    r_iae = pooled_ratio(jobs, without, preset, "iae")
    r_tail = pooled_ratio(jobs, without, preset, "tail_max_e")
    mi, mt = median(r_iae), median(r_tail)
    up, tie, down = tie_split(r_iae)
    a, b = pooled(jobs, preset), pooled(jobs, without)
    return (
        mi,
        mt,
        f"over {r_iae.size} paired runs, IAE({without}) / IAE({preset}) has median {ratio(mi)} and the tail-error "
        f"ratio {ratio(mt)} (the {preset} row lower in {fmt(up, 3)} % of the pairs, equal to 10⁻⁶ in {fmt(tie, 3)} "
        f"%, higher in {fmt(down, 3)} %); funnel held {pct(a[0], a[2])} against {pct(b[0], b[2])}",
    )


def _claim_ii(ev: Evaluation) -> str:
    """Claim (ii) the composite update, for both presets, with the mechanism."""
    every = main_jobs(ev)
    mi, mt, numbers = _ablation(ev, every, "no_composite", "paper")
    _, _, mech = paper_mechanism(ev)
    fav_sh, fav_nc = success_gaps(ev, "paper", "no_composite")
    gaps = ""
    if fav_sh:
        gaps += " The composite update held the funnel more often in " + "; ".join(fav_sh) + "."
    if fav_nc:
        gaps += " γ₂ = 0 held it more often in " + "; ".join(fav_nc) + "."
    text = (
        "**(ii) The composite (SPM) update tracks better than the plain Lyapunov update.** "
        f"**Paper preset: {_ratio_verdict(mi, mt, 'the composite update tracks better')}** "
        f"(all nominal-rate Monte Carlo jobs: {numbers}).{gaps} {mech}"
        "How the estimates are updated then cannot matter. "
    )
    rec_jobs = main_jobs(ev, undisturbed=True) + ev.group("plant")
    ri, rt, rnum = _ablation(ev, rec_jobs, "rec_no_composite", "recommended")
    if not math.isnan(ri):
        text += (
            f"**Recommended preset: {_ratio_verdict(ri, rt, 'the composite update tracks better')}** "
            f"(undisturbed and harder-plant jobs: {rnum}). " + _rec_mechanism(ev)
        )
        text += (
            "Here the update law does act on u, and the measured ratio is its effect."
            if ri > 1.05 or rt > 1.05 or ri < 0.95 or rt < 0.95
            else "Here the update law acts on u, and still changes the result by less than 5 %."
        )
    return text


def _claim_iii(ev: Evaluation) -> str:
    """Claim (iii) the smooth switch (the paper preset's ablation)."""
    und = main_jobs(ev, undisturbed=True)
    every = main_jobs(ev)
    ns = pooled(every, "no_switch")
    nsu = pooled(und, "no_switch")
    shu = pooled(und, "paper")
    det_ns = median(pooled_metric(und, "no_switch", "min_det"))
    shares = []
    for sc in ev.config.scenarios:
        jobs = [jr for jr in und if jr.job.scenario == sc]
        shares.append(f"{SCENARIOS[sc].label} {fmt(median(pooled_metric(jobs, 'paper', 'switch_share')), 2)}")
    errs = Counter(e for jr in every if "no_switch" in jr.runs for e in jr.runs["no_switch"].errors if e)
    chat_ns = median(pooled_metric(und, "no_switch", "chatter"))
    chat_sh = median(pooled_metric(und, "paper", "chatter"))
    tail_ns = median(pooled_metric(und, "no_switch", "tail_max_e"))
    tail_sh = median(pooled_metric(und, "paper", "tail_max_e"))
    if nsu[2] and nsu[0] < shu[0]:
        verdict = "**Supported (paper preset)**"
    elif nsu[2]:
        verdict = "**Not supported (paper preset)**"
    else:
        verdict = "**Not measured**"
    text = (
        f"**(iii) The smooth switch avoids the control singularity.** {verdict}. Without it (u = u_a, the paper "
        f"preset's estimates), the undisturbed runs held the funnel in {pct(nsu[0], nsu[2])} of cases, against "
        f"{pct(shu[0], shu[2])} with it; over all conditions, {pct(ns[0], ns[2])}. {ns[2] - ns[1]} runs "
        "failed outright"
        + (f" ({', '.join(f'{v}× “{k}”' for k, v in errs.items())})" if errs else "")
        + ". The smallest |det B̂| of a run without the switch has median "
        f"{fmt(det_ns)}, so B̂⁻¹ is huge and its direction arbitrary; the voltage limit then decides u, "
        f"and the chattering index rises from {fmt(chat_sh)} to {fmt(chat_ns)} V/s (medians). The switch "
        "avoids this by handing the loop to the sliding-mode term. The paper preset's median share of time with "
        "ϱ > 0.5 was: " + "; ".join(shares) + ". "
    )
    if median(pooled_metric(und, "paper", "switch_share")) < 0.5:
        text += (
            "So with the paper preset the controller is mostly the sliding-mode controller; the paper "
            "describes the adaptive law leading first and then handing over, which is not what happens. "
        )
    text += (
        f"Where u_a alone survives, its median tail error is {fmt(tail_ns)}, against {fmt(tail_sh)} with the "
        "switch. " + _rec_mechanism(ev) + "The recommended preset keeps its determinant away from 0 by the "
        "projection (docs/derivation.md §9), so the switch stays near 1 there."
    )
    return text


def _claim_iv(ev: Evaluation) -> str:
    """Claim (iv) the fuzzy approximation, for both presets."""
    und = main_jobs(ev, undisturbed=True)
    plant = ev.group("plant")
    mi, mt, numbers = _ablation(ev, und, "no_fuzzy", "paper")
    _, _, mech = paper_mechanism(ev)
    r_ct = median(pooled_ratio(und, "paper", "ct", "iae"))
    r_ct_rec = median(pooled_ratio(und, "recommended", "ct", "iae"))
    tail_ct = median(pooled_metric(und, "ct", "tail_max_e"))
    tail_ct_no = median(pooled_metric(und, "ct_no_eta", "tail_max_e"))
    r_eta = median(pooled_ratio(und, "ct_no_eta", "ct", "iae"))
    text = (
        "**(iv) Fuzzy approximation removes the need for a regressor.** By construction the controller needs "
        "no regressor for η; what can be measured is what the fuzzy part contributes against a constant basis "
        "(all membership centres at 0: η̂ is an adaptive bias). "
        f"**Paper preset: {_ratio_verdict(mi, mt, 'the fuzzy approximation does measurable work')}** "
        f"(undisturbed jobs: {numbers}). {mech}"
    )
    for jobs, where in ((und, "undisturbed"), (plant, "harder-plant")):
        ri, rt, rnum = _ablation(ev, jobs, "rec_no_fuzzy", "recommended")
        if not math.isnan(ri):
            text += (
                f"**Recommended preset, {where} jobs: "
                f"{_ratio_verdict(ri, rt, 'the fuzzy approximation does measurable work')}** ({rnum}). "
            )
    text += _rec_mechanism(ev) + (
        "η̂ is in use there, so the constant basis is a real alternative; docs/derivation.md §9 explains why "
        "a bias adapted at the preset's γ₁ = 1 keeps up with η along these paths. "
        f"The unknown term h of the paper's plant matters little: computed torque that ignores h has "
        f"{ratio(r_eta)}× the IAE of computed torque with the true h (tail {fmt(tail_ct_no)} against "
        f"{fmt(tail_ct)}). Against computed torque with the true model, the paper preset has {ratio(r_ct)}× "
        f"its IAE and the recommended preset {ratio(r_ct_rec)}×."
    )
    return text


def claims(ev: Evaluation) -> str:
    """The paper's four claims, each with its verdict per preset and the numbers behind it."""
    return "\n\n".join(f(ev) for f in (_claim_i, _claim_ii, _claim_iii, _claim_iv))


def _back_times(cr: ControllerRuns) -> FloatArray:
    """Re-entry times of the completed runs that left the funnel and came back."""
    m = cr.metrics
    ok = (m["completed"] > 0.5) & (m["left_funnel"] > 0.5) & np.isfinite(m["recovery"])
    out: FloatArray = m["recovery"][ok]
    return out


def _breaks_rate(ev: Evaluation) -> list[str]:
    """The rate sweep's lines of :func:`breaks`."""
    lines = []
    for sc in ev.config.sweep_scenarios:
        jobs = ev.sweep(sc)
        if not jobs:
            continue
        fails = [
            f"{j.job.rate_hz:g} Hz ({pct(int(j.runs['paper'].metrics['success'].sum()), j.job.n_runs)} held)"
            for j in jobs
            if j.runs["paper"].metrics["success"].mean() < 1.0
        ]
        lo, hi = jobs[0], jobs[-1]

        def tail(j: JobResult, key: str) -> str:
            return fmt(med(summarise(j.runs[key]), "tail_max_e"))

        lines.append(
            f"- **Control rate**, {SCENARIOS[sc].label}: "
            + (
                "held the funnel in every run at every rate tested. "
                if not fails
                else "funnel lost in some runs at " + ", ".join(fails) + ". "
            )
            + f"The median tail error goes from {tail(lo, 'paper')} at {lo.job.rate_hz:g} Hz to "
            f"{tail(hi, 'paper')} at {hi.job.rate_hz:g} Hz (the PID's: {tail(lo, 'pid')} to "
            f"{tail(hi, 'pid')})."
        )
    return lines


def _breaks_push(ev: Evaluation) -> list[str]:
    """The push sweep's line of :func:`breaks`."""
    lines = []
    pushes = ev.pushes()
    if pushes:
        held = [push_force(j.job) for j in pushes if j.runs["paper"].metrics["success"].mean() >= 1.0]
        sm = [summarise(j.runs["paper"]) for j in pushes]
        pm = [summarise(j.runs["pid"]) for j in pushes]
        left, back = sum(x["left_funnel"] for x in sm), sum(x["re_entered"] for x in sm)
        failed = sum(x["runs"] - x["completed"] for x in sm)
        t_sh = median(np.concatenate([_back_times(j.runs["paper"]) for j in pushes]))
        t_pid = median(np.concatenate([_back_times(j.runs["pid"]) for j in pushes]))
        lines.append(
            "- **Pushes** (Case 1 circle, ±30 % plant): "
            + (f"every run held the funnel up to {fmt(max(held))} N. " if held else "")
            + f"Over all push forces, {left} completed runs left the funnel and {back} of them came back "
            f"inside (median re-entry {fmt(t_sh)} s after the push began); {failed} more failed outright. "
            f"The PID came back in {sum(x['re_entered'] for x in pm)} of the "
            f"{sum(x['left_funnel'] for x in pm)} runs in which it left (median {fmt(t_pid)} s). Coming back "
            "is the work of the recovery guard (docs/derivation.md, D8); the literal and no-switch variants "
            "run without it."
        )
    return lines


def _breaks_conditions(ev: Evaluation) -> list[str]:
    """The disturbed conditions' lines of :func:`breaks`."""
    lines = []
    noise = [jr for jr in main_jobs(ev, undisturbed=False) if jr.job.condition.key == "noise"]
    if noise:
        q_noise = median(pooled_metric(noise, "paper", "switch_share"))
        q_mc = median(
            pooled_metric([jr for jr in main_jobs(ev, True) if jr.job.condition.key == "mc"], "paper", "switch_share")
        )
        ch_noise = median(pooled_metric(noise, "paper", "tail_chatter"))
        ch_mc = median(
            pooled_metric([jr for jr in main_jobs(ev, True) if jr.job.condition.key == "mc"], "paper", "tail_chatter")
        )
        who = (
            f"changes who is in charge: the share of time with ϱ > 0.5 goes from {fmt(q_mc, 2)} "
            f"(±30 % plant) to {fmt(q_noise, 2)}, as the noisy s drives ϑ̂_a until det B̂ clears w"
            if q_noise > q_mc + 0.1
            else f"leaves ϱ alone (share with ϱ > 0.5: {fmt(q_mc, 2)} without, {fmt(q_noise, 2)} with noise)"
        )
        lines.append(
            f"- **Sensor noise**, paper preset, {who}. The tail chattering index goes from {fmt(ch_mc)} to "
            f"{fmt(ch_noise)} V/s (medians)."
        )
    for key, label in (
        ("push", "150 N push (every scenario)"),
        ("sat6", "6 V supply"),
        ("noise", "sensor noise"),
        ("delay", "one-sample delay"),
    ):
        jobs = [jr for jr in main_jobs(ev, undisturbed=False) if jr.job.condition.key == key]
        if jobs:
            s, _, n = pooled(jobs, "paper")
            rec = pooled(jobs, "recommended")
            p = pooled(jobs, "pid")
            q = pooled(jobs, "ct")
            worst = [
                f"{SCENARIOS[jr.job.scenario].label} "
                f"{pct(int(jr.runs['paper'].metrics['success'].sum()), jr.job.n_runs)}"
                for jr in jobs
            ]
            lines.append(
                f"- **{label}**: funnel held by the paper preset {pct(s, n)} ({'; '.join(worst)}), the "
                f"recommended preset {pct(rec[0], rec[2])}, PID "
                f"{pct(p[0], p[2])}, computed torque {pct(q[0], q[2])}."
            )
    return lines


def breaks(ev: Evaluation) -> str:
    """Where the paper preset stops holding the funnel, from the sweeps and the disturbed
    conditions."""
    return "\n".join(_breaks_rate(ev) + _breaks_push(ev) + _breaks_conditions(ev))
