"""Sensor models: truth, encoders (quantised, through the forward kinematics), gyro
(bias and angle random walk), delay, and their composition, on plant (11) and MuJoCo."""

from __future__ import annotations

import math
from collections.abc import Callable
from types import SimpleNamespace

import numpy as np
import pytest

import omrctl
from omrctl.world.plant import Plant, PlantBank
from omrctl.world.sensors import Delayed, EncoderOdometry, Gyro, TrueState, WheelEncoders, as_noise_model

DT = 1e-3
U = np.array([[1.0, 2.0, 3.0], [3.0, -2.0, 1.0]])


def _drive(plant: PlantBank, sensors: list, seconds: float) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Step ``plant`` under U, reading every sensor at every sample (t = 0 .. seconds)."""
    out: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in sensors]
    n = round(seconds / DT)
    for k in range(n + 1):
        for s, rec in zip(sensors, out, strict=True):
            rec.append(s.measure(k * DT, plant))
        if k < n:
            plant.advance(U, DT)
    return out


def test_true_state_is_the_plant_state() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.2, 0.3], [0.0, 0.1, 0.0])
    xi, xd = TrueState().measure(0.0, plant)
    assert np.array_equal(xi, plant.xi) and np.array_equal(xd, plant.xi_dot)
    xi[0, 0] = 99.0  # a copy: the plant is not touched
    assert plant.xi[0, 0] == 0.1


def test_fine_encoders_and_true_heading_give_the_true_velocity() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.1, 0.1])
    odo = EncoderOdometry(encoders=WheelEncoders(counts_per_rev=2**30), gyro=None)
    (rec,) = _drive(plant, [odo], 0.5)
    xi_m, xd_m = rec[-1]
    # the speed is a difference quotient over one period: the mean over [t - dt, t]
    assert np.abs(xd_m - plant.xi_dot).max() < 0.01 * np.abs(plant.xi_dot).max()
    assert np.abs(xi_m - plant.xi).max() < 1e-3


def test_encoder_speed_is_quantised_to_counts_per_period() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.1, 0.1])
    enc = WheelEncoders(counts_per_rev=1024)
    speeds = []
    for k in range(301):
        speeds.append(enc.speeds(k * DT, plant))
        plant.advance(U, DT)
    q = 2 * math.pi / 1024 / DT  # one count per period, in rad/s
    s = np.array(speeds)
    assert np.array_equal(s[0], np.zeros((2, 3)))  # no count difference yet
    np.testing.assert_allclose(s / q, np.round(s / q), atol=1e-9)
    true = plant.wheel_speeds()
    assert np.abs(s[-1] - true).max() <= q * 1.5
    # a window of 10 samples averages down to a tenth of a count per period
    wide = WheelEncoders(counts_per_rev=1024, window=10)
    plant.reset([0.1, 0.1, 0.1])
    for k in range(301):
        w = wide.speeds(k * DT, plant)
        plant.advance(U, DT)
    assert np.abs(w - true).max() < 0.3 * q


def test_gyro_drifts_by_its_bias_and_random_walks_by_its_density() -> None:
    n = 4000
    plant = PlantBank(n=n, h=None)
    plant.reset([0.0, 0.0, 0.5])
    biased = Gyro(bias=0.01, noise_density=0.0)
    noisy = Gyro(bias=0.0, noise_density=0.002, seed=5)
    for k in range(1001):
        hb = biased.heading(k * DT, plant)
        hn = noisy.heading(k * DT, plant)
    np.testing.assert_allclose(hb - plant.xi[:, 2], 0.01 * 1.0, atol=1e-12)  # robot at rest
    walk = hn - plant.xi[:, 2]
    assert float(np.std(walk)) == pytest.approx(0.002 * math.sqrt(1.0), rel=0.05)
    assert abs(float(np.mean(walk))) < 4 * 0.002 / math.sqrt(n)


def test_gyro_follows_a_turning_robot() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.1, 0.1])
    gyro = Gyro(bias=0.0, noise_density=0.0)
    for k in range(1001):
        h = gyro.heading(k * DT, plant)
        if k < 1000:
            plant.advance(U, DT)
    assert np.abs(h - plant.xi[:, 2]).max() < 1e-4 * np.abs(plant.xi[:, 2]).max()


def test_odometry_position_drifts_with_the_gyro_bias() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.1, 0.1])
    clean = EncoderOdometry(encoders=WheelEncoders(2**30), gyro=Gyro(0.0, 0.0))
    biased = EncoderOdometry(encoders=WheelEncoders(2**30), gyro=Gyro(0.05, 0.0))
    external = EncoderOdometry(encoders=WheelEncoders(2**30), gyro=Gyro(0.05, 0.0), position="true")
    rc, rb, rx = _drive(plant, [clean, biased, external], 1.0)
    err_clean = np.abs(rc[-1][0][:, :2] - plant.xi[:, :2]).max()
    err_biased = np.abs(rb[-1][0][:, :2] - plant.xi[:, :2]).max()
    assert err_clean < 2e-3 < err_biased  # a wrong heading rotates the integrated velocity
    assert np.array_equal(rx[-1][0][:, :2], plant.xi[:, :2])
    np.testing.assert_allclose(rb[-1][0][:, 2] - plant.xi[:, 2], 0.05, atol=1e-3)


def test_delay_returns_the_previous_sample_and_composes() -> None:
    plant = PlantBank(n=2, h=None)
    plant.reset([0.1, 0.1, 0.1])
    truth, late = TrueState(), Delayed(1)
    late_odo = Delayed(2, EncoderOdometry(gyro=Gyro(seed=1)))
    odo = EncoderOdometry(gyro=Gyro(seed=1))
    rt, rl, rlo, ro = _drive(plant, [truth, late, late_odo, odo], 0.05)
    assert np.array_equal(rl[0][0], rt[0][0])  # the first sample until the line fills
    for k in range(1, len(rt)):
        assert np.array_equal(rl[k][0], rt[k - 1][0])
    for k in range(2, len(ro)):
        assert np.array_equal(rlo[k][1], ro[k - 2][1])


def test_time_going_backwards_starts_afresh() -> None:
    plant = PlantBank(n=1, h=None)
    plant.reset([0.0, 0.0, 0.0])
    gyro = Gyro(bias=1.0, noise_density=0.0)
    gyro.heading(0.0, plant)
    assert gyro.heading(0.5, plant)[0] == pytest.approx(0.5)
    assert gyro.heading(0.0, plant)[0] == 0.0  # a new run: heading from the truth again


def test_works_with_the_scalar_plant_in_its_own_form() -> None:
    plant = Plant(h=None)
    plant.reset((0.1, 0.1, 0.1))
    odo = EncoderOdometry(gyro=Gyro(seed=2))
    late = Delayed(1, EncoderOdometry(gyro=Gyro(seed=2)))
    for k in range(100):
        xi, xd = odo(k * DT, plant)
        xl, _ = late(k * DT, plant)
        plant.advance((1.0, 2.0, 3.0), DT)
    assert xi.shape == (3,) and xl.shape == (3,)
    assert np.isfinite(xi).all() and np.isfinite(xd).all()
    assert TrueState()(0.0, plant)[0].tolist() == list(plant.xi)


def test_closed_loop_through_simulate_with_encoders() -> None:
    """The paper controller on plant (11), seeing encoder velocities and a gyro
    heading: it still holds the funnel over a short run (the sensors feed the loop)."""
    plant = Plant()
    sensor = EncoderOdometry(gyro=Gyro(seed=3), position="true")
    res = omrctl.simulate(
        omrctl.Controller(omrctl.Params.paper(1)),
        plant=plant,
        xi0=(0.1, 0.1, 0.1),
        duration=3.0,
        noise=as_noise_model(sensor, plant),
        progress=False,
    )
    assert res.metrics.funnel_held
    # the controller saw the quantised, differenced velocity, not the truth
    assert not np.allclose(res.e, res.tracking_error)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: WheelEncoders(counts_per_rev=0), "counts_per_rev"),
        (lambda: WheelEncoders(window=0), "window"),
        (lambda: Gyro(noise_density=-1.0), "noise_density"),
        (lambda: Gyro(bias=float("nan")), "bias"),
        (lambda: EncoderOdometry(position="gps"), "position"),  # type: ignore[arg-type]
        (lambda: EncoderOdometry(robot=SimpleNamespace(r=-0.05, l=0.4)), "robot.r"),
        (lambda: Delayed(-1), "steps"),
    ],
)
def test_bad_settings_name_their_field(make: Callable[[], object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        make()


def test_encoders_see_a_spinning_wheel_on_mujoco() -> None:
    """On MuJoCo the encoders read the wheel joints: when a wheel spins (12 V on wheel 3
    at mu = 1, stall force 96 N against 33 N of grip) the encoder velocity overstates
    the robot's true velocity; on plant (11) the two agree by construction."""
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed")
    from omrctl.world.mujoco import ModelOptions, MujocoPlant

    def speeds(mu: float) -> tuple[float, float]:
        plant = MujocoPlant(options=ModelOptions(mu=mu))
        plant.reset([0.1, 0.1, 0.1])
        odo = EncoderOdometry(encoders=WheelEncoders(2**20), gyro=None)
        for k in range(151):
            _, xd_m = odo.measure(k * DT, plant)
            if k < 150:
                plant.advance([0.0, 0.0, 12.0], DT)
        return float(np.hypot(xd_m[0, 0], xd_m[0, 1])), float(np.hypot(*plant.xi_dot[0, :2]))

    measured, true = speeds(1.0)
    assert measured > 1.5 * true
    measured, true = speeds(4.0)  # 4 x 33 N of grip: the wheel rolls, the encoders agree
    assert measured == pytest.approx(true, rel=0.05)
