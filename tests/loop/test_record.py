"""omrctl.loop.record: the trace recorder (fields, rows, decimation) and the observer that
feeds the streaming metrics."""

from __future__ import annotations

import numpy as np
import pytest

import omrctl
from omrctl.loop import Accumulate, Recorder, run
from omrctl.loop.baselines import Funnel
from omrctl.loop.metrics import MetricsAccumulator
from omrctl.loop.record import STATE_FIELDS
from omrctl.world.plant import PlantBank
from omrctl.world.references import Circle

XI0 = np.array([[0.1, 0.1, 0.1], [0.15, 0.05, 0.0], [0.12, 0.1, 0.05]])


def _run(*observers: object, duration: float = 0.5, block_size: int = 64) -> None:
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=3)
    run(bank, PlantBank(n=3), Circle(), rate_hz=1000.0, duration=duration, xi0=XI0, observers=observers,  # type: ignore[arg-type]
        block_size=block_size)  # fmt: skip


def test_a_recorder_keeps_its_fields_rows_and_every_nth_sample_across_blocks() -> None:
    full = Recorder(("t", "xi", "ref", "u"))
    part = Recorder(("t", "xi", "ref", "u"), rows=[2, 0], every=7)
    _run(full, part)
    a, b = full.arrays(), part.arrays()
    assert set(a) == {"t", "xi", "ref", "u"}
    assert a["t"].shape == (501,) and a["xi"].shape == (501, 3, 3) and a["u"].shape == (501, 3, 3)
    np.testing.assert_array_equal(a["t"], np.arange(501) * 1e-3)
    keep = np.arange(0, 501, 7)  # sample k is kept when k % 7 == 0, whatever the block it falls in
    np.testing.assert_array_equal(b["t"], a["t"][keep])
    np.testing.assert_array_equal(b["xi"], a["xi"][keep][:, [2, 0]])
    np.testing.assert_array_equal(b["u"], a["u"][keep][:, [2, 0]])
    np.testing.assert_array_equal(b["ref"], a["ref"][keep])  # the reference has no rows to pick
    np.testing.assert_array_equal(a["xi"][0], XI0)


def test_the_recorded_arrays_are_copies_and_an_empty_recorder_gives_empty_arrays() -> None:
    rec = Recorder(("t", "xi"))
    assert {k: v.shape for k, v in rec.arrays().items()} == {"t": (0,), "xi": (0,)}
    _run(rec, duration=0.1, block_size=8)
    first = rec.arrays()["xi"].copy()
    assert first.shape == (101, 3, 3) and len({float(v) for v in first[:, 0, 0]}) > 50
    np.testing.assert_array_equal(rec.arrays()["xi"], first)  # later blocks did not overwrite earlier ones


def test_a_recorder_refuses_an_unknown_field() -> None:
    with pytest.raises(ValueError, match=r"Recorder: unknown fields \['nope'\]"):
        Recorder(("t", "nope"))
    assert set(STATE_FIELDS) == {"t", "xi", "xi_dot", "ref", "u_plant", "alive", "limited"}


def test_accumulate_judges_against_the_given_funnel_or_the_controllers_own() -> None:
    """Against the paper's funnel the runs hold; against a funnel 100 times narrower, with
    the same trajectories, they do not. Without a funnel, the controller's own ρ (the
    paper's) gives the paper funnel's verdict."""
    wide, narrow, own = (MetricsAccumulator(3, t_end=0.5, tail_window=0.2, period=1e-3) for _ in range(3))
    funnel = Funnel()
    _run(Accumulate(wide, funnel.rho), Accumulate(narrow, lambda t: funnel.rho(t) / 100.0), Accumulate(own))
    assert wide.summary()["held"].all()
    assert not narrow.summary()["held"].any()
    np.testing.assert_allclose(own.summary()["max_ratio"], wide.summary()["max_ratio"], rtol=1e-9)
    assert narrow.summary()["max_ratio"] == pytest.approx(100.0 * wide.summary()["max_ratio"], rel=1e-9)
    assert Accumulate(own).outputs == ("switch", "det", "saturated", "gain_capped", "rho")
    assert "rho" not in Accumulate(own, funnel.rho).outputs
