"""Table 1 error statistics and NEES bounds (paper §VI)."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from boresight.estimation import average_nees_bounds, estimation_errors, nees
from boresight.estimation.evaluate import MOTION_PHASES, motion_phases, nees_by_phase
from boresight.target.state import TargetTrack


def test_table1_columns_absolute_errors_and_heading_wrap():
    truth = np.array([[0.0, 0.0, 5.0, math.radians(179.0)],
                      [10.0, 0.0, 5.0, math.radians(-179.0)],
                      [20.0, 0.0, 5.0, 0.0]])
    means = np.array([[1.0, -2.0, 6.0, math.radians(-179.0)],   # heading error 2 deg
                      [7.0, 2.0, 5.0, math.radians(179.0)],     # heading error 2 deg
                      [20.0, 0.0, 1.0, math.radians(4.0)]])
    r = estimation_errors(truth, means)
    assert r["north_error_m"] == pytest.approx({"mean": 4 / 3, "std": np.std([1, 3, 0])})
    assert r["east_error_m"]["mean"] == pytest.approx(4 / 3)
    assert r["speed_error_mps"] == pytest.approx({"mean": 5 / 3, "std": np.std([1, 0, 4])})
    assert r["heading_error_deg"] == pytest.approx({"mean": 8 / 3, "std": np.std([2, 2, 4])})
    assert math.isnan(r["nees_mean"]) and r["n"] == 3
    track = TargetTrack(t=[0, 1, 2], north=truth[:, 0], east=truth[:, 1], down=[0, 0, 0],
                        speed=truth[:, 2], heading=truth[:, 3])
    assert estimation_errors(track, means)["heading_error_deg"]["mean"] == pytest.approx(8 / 3)


def test_nees_and_missing_estimates():
    truth = np.zeros((3, 4))
    means = np.array([[1.0, 2.0, 0.0, 0.0], [np.nan] * 4, [0.0, 0.0, 3.0, 2 * math.pi + 0.5]])
    covs = np.array([np.eye(4), np.eye(4), np.diag([1.0, 1.0, 9.0, 0.25])])
    n = nees(truth, means, covs)
    assert n[0] == pytest.approx(5.0) and math.isnan(n[1]) and n[2] == pytest.approx(2.0)
    r = estimation_errors(truth, means, covs)
    assert r["n"] == 2 and r["nees_mean"] == pytest.approx(3.5)
    with pytest.raises(ValueError):
        estimation_errors(np.zeros((3, 3)), means)


def test_average_nees_bounds_have_the_stated_coverage():
    lo, hi = average_nees_bounds(20)
    assert (lo, hi) == pytest.approx((chi2.ppf(0.025, 80) / 20, chi2.ppf(0.975, 80) / 20))
    assert lo == pytest.approx(2.8577, abs=1e-3) and hi == pytest.approx(5.3314, abs=1e-3)
    rng = np.random.default_rng(0)
    anees = rng.chisquare(4, size=(20000, 20)).mean(axis=1)
    coverage = np.mean((anees >= lo) & (anees <= hi))
    assert coverage == pytest.approx(0.95, abs=0.006)
    assert average_nees_bounds(1, dof=2, probability=0.5)[0] == pytest.approx(
        chi2.ppf(0.25, 2))
    with pytest.raises(ValueError):
        average_nees_bounds(0)


def test_the_chi_square_quantile_is_scipys_to_the_bit():
    """``chi2_ppf`` (no scipy.stats import at run time) is scipy.stats.chi2.ppf exactly."""
    from scipy.stats import chi2

    from boresight.estimation.base import chi2_ppf

    for p in (0.025, 0.5, 0.95, 0.975, 0.99, 0.999, 0.9973):
        for dof in (1, 2, 4, 6, 32, 80):
            assert float(chi2_ppf(p, dof)) == float(chi2.ppf(p, dof)), (p, dof)


def test_motion_phases_tell_cruise_turns_speed_changes_and_stops_apart():
    """10 s straight at 8 m/s, 5 s turning at 0.2 rad/s, 4 s braking at 2 m/s^2, 5 s
    stopped: each stretch gets its phase (a frame either side of a change may take the
    neighbour's, the rates being central differences)."""
    t = np.arange(0.0, 24.0, 0.1)
    speed = np.select([t < 15.0, t < 19.0], [8.0, 8.0 - 2.0 * (t - 15.0)], default=0.0)
    heading = np.clip(t - 10.0, 0.0, 5.0) * 0.2
    truth = np.column_stack([np.zeros_like(t), np.zeros_like(t), speed, heading])
    ph = motion_phases(t, truth)
    name = np.array(MOTION_PHASES)[ph]
    for lo, hi, want in [(0.2, 9.8, "cruise"), (10.2, 14.8, "turning"),
                         (15.2, 18.7, "speed change"), (19.2, 23.9, "stopped")]:
        inside = (t > lo) & (t < hi)
        assert set(name[inside]) == {want}, (lo, hi, set(name[inside]))
    with pytest.raises(ValueError, match="times"):
        motion_phases(t[:-1], truth)


def test_nees_by_phase_groups_the_finite_values():
    phases = np.array([0, 0, 0, 1, 3, 3])
    values = np.array([1.0, 2.0, 6.0, 9.0, np.nan, 4.0])
    got = nees_by_phase(phases, values)
    assert set(got) == {"cruise", "turning", "stopped"}          # no speed change occurs
    assert got["cruise"] == pytest.approx({"share": 0.6, "mean": 3.0, "median": 2.0})
    assert got["turning"] == pytest.approx({"share": 0.2, "mean": 9.0, "median": 9.0})
    assert got["stopped"] == pytest.approx({"share": 0.2, "mean": 4.0, "median": 4.0})
    assert sum(v["share"] for v in got.values()) == pytest.approx(1.0)
