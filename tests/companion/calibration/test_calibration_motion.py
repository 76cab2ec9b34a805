"""The motion constants from timed runs: the run model, the fit, the wheels' lag."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.motion import TimedRun, TrackedRun, fit_motion, run_distance, simulate_run

RAMP = 0.425
RATES = {"forward": 0.301, "backward": 0.298, "spin_left": 2.87, "spin_right": 2.84}
DEADBAND = 30 / 255


def runs(curvature: float = -0.1) -> list[TimedRun]:
    out = []
    for duty, duration in ((0.25, 2.5), (0.5, 1.4), (1.0, 1.0)):
        for kind, rate in RATES.items():
            distance = run_distance(rate, DEADBAND, duty, duration, RAMP)
            turn = 0.0
            if kind == "forward":
                turn = curvature * distance
            elif kind == "backward":
                turn = -curvature * distance
            out.append(TimedRun(kind, duty, duration, distance, turn))  # type: ignore[arg-type]
    return out


def test_the_run_model_is_the_integral_of_the_simulated_chain() -> None:
    for lag in (0.0, 0.08, 0.2):
        end = simulate_run(0.5, 0.3, DEADBAND, RAMP, 1.2, lag, np.array([3.0]))[0]
        assert end == pytest.approx(run_distance(0.3, DEADBAND, 0.5, 1.2, RAMP), rel=2e-3)
    assert run_distance(0.3, DEADBAND, 0.1, 1.0, RAMP) == 0.0  # below the dead band


def test_exact_runs_give_the_constants() -> None:
    fit = fit_motion(runs(), RAMP)
    c = fit.constants
    assert c.forward_m_s_at_full == pytest.approx(RATES["forward"], rel=1e-6)
    assert c.backward_m_s_at_full == pytest.approx(RATES["backward"], rel=1e-6)
    assert c.spin_left_rad_s_at_full == pytest.approx(RATES["spin_left"], rel=1e-6)
    assert c.spin_right_rad_s_at_full == pytest.approx(RATES["spin_right"], rel=1e-6)
    assert c.deadband_duty == pytest.approx(DEADBAND, rel=1e-6)
    assert c.straight_curvature_rad_per_m == pytest.approx(-0.1, rel=1e-9)
    assert c.measured
    assert max(fit.residual_pct.values()) < 1e-4


def test_the_curvature_comes_with_the_error_its_runs_allow() -> None:
    # exact runs: no scatter, no error
    assert fit_motion(runs(), RAMP).curvature_std_rad_per_m == pytest.approx(0.0, abs=1e-9)
    # each straight run's turn also carries a random walk of σ √distance (the slip): over
    # many calibrations the standard error the fit gives is the curvature's real spread
    rng = np.random.default_rng(3)
    sigma = 0.01  # [rad/√m]
    errors, stds = [], []
    for _ in range(300):
        noisy = [
            TimedRun(r.kind, r.duty, r.duration_s, r.distance,
                     r.turn_rad + sigma * np.sqrt(r.distance) * rng.normal())
            if r.kind in ("forward", "backward") else r
            for r in runs()
        ]  # fmt: skip
        fit = fit_motion(noisy, RAMP)
        errors.append(fit.constants.straight_curvature_rad_per_m + 0.1)
        stds.append(fit.curvature_std_rad_per_m)
    spread = float(np.std(errors))
    assert float(np.median(stds)) == pytest.approx(spread, rel=0.25)
    assert np.mean(np.abs(errors) < 2 * np.array(stds)) > 0.85


def test_the_lag_is_told_from_latency_by_the_shape_of_the_motion() -> None:
    times = np.arange(0.0, 1.6, 1 / 30)
    latency = 0.035  # the camera's frames show the robot 35 ms late
    samples = simulate_run(1.0, 0.301, DEADBAND, RAMP, 1.0, 0.08, times - latency)
    tracked = [TrackedRun("forward", 1.0, 1.0, tuple(zip(times, samples, strict=True)))]
    fit = fit_motion(runs(), RAMP, tracked)
    assert fit.constants.response_s == pytest.approx(0.08, abs=0.004)


def test_missing_runs_are_said() -> None:
    with pytest.raises(CalibrationError, match="spin right"):
        fit_motion([r for r in runs() if r.kind != "spin_right"], RAMP)
    with pytest.raises(CalibrationError, match="two duties"):
        fit_motion([r for r in runs() if r.duty == 1.0], RAMP)
