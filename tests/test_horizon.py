"""Dynamic look-ahead horizon, eq. 27 / Fig. 4, step by step with hand numbers."""

from __future__ import annotations

import numpy as np
import pytest

from boresight.planning.horizon import DynamicHorizon, FixedHorizon


def test_fixed_horizon():
    h = FixedHorizon(15.0)
    assert h.update(0.0, np.zeros(2), True) == 15.0
    assert h.update(1.0, np.array([100.0, 0.0]), False) == 15.0
    with pytest.raises(ValueError):
        FixedHorizon(0.0)


def test_eq27_step_by_step():
    # k = 0.5 s/m, T_s = 1 s, T_max = 20, T_min = 5, start at T_max
    h = DynamicHorizon(t_max=20.0, t_min=5.0, gain=0.5, period=1.0)
    # t0: no history -> bracket 0, T stays 20
    assert h.update(0.0, np.array([0.0, 0.0]), True) == pytest.approx(20.0)
    # t1: d(0,1) = 5 known, d(-1,0) unknown -> T stays 20
    assert h.update(1.0, np.array([5.0, 0.0]), True) == pytest.approx(20.0)
    # t2: target moved 5 then 7 m: T = 20 - 0.5 (7 - 5) = 19
    assert h.update(2.0, np.array([12.0, 0.0]), True) == pytest.approx(19.0)
    assert h.last_bracket == pytest.approx(2.0)
    # t3: moved 3 m east (|(12,3)-(12,0)| = 3): T = 19 - 0.5 (3 - 7) = 21 -> clipped to 20
    assert h.update(3.0, np.array([12.0, 3.0]), True) == pytest.approx(20.0)
    # t4: 3-4-5 step of 5 m: T = 20 - 0.5 (5 - 3) = 19
    assert h.update(4.0, np.array([15.0, 7.0]), True) == pytest.approx(19.0)
    # t5: target not seen -> T_max
    assert h.update(5.0, np.array([40.0, 7.0]), False) == pytest.approx(20.0)
    # t6: seen, moved 25 then 30 m: 20 - 0.5 * 5 = 17.5
    assert h.update(6.0, np.array([70.0, 7.0]), True) == pytest.approx(17.5)
    # t7: speeds up a lot: moved 30 then 60 m: 17.5 - 15 = 2.5 -> clipped to T_min = 5
    assert h.update(7.0, np.array([130.0, 7.0]), True) == pytest.approx(5.0)


def test_constant_speed_keeps_horizon():
    h = DynamicHorizon(t_max=20.0, t_min=10.0, gain=2.0, period=1.0, t_init=14.0)
    for k in range(10):
        T = h.update(float(k), np.array([5.0 * k, 0.0]), True)
    assert T == pytest.approx(14.0)


def test_distance_is_path_length_and_history_pruned():
    h = DynamicHorizon(period=1.0)
    for k, p in enumerate([(0, 0), (3, 4), (3, 8), (6, 12), (6, 20)]):
        h.update(float(k), np.array(p, dtype=float), True)
    assert h.distance(3.0, 4.0) == pytest.approx(8.0)
    assert h.distance(2.0, 3.0) == pytest.approx(5.0)
    assert h.distance(2.5, 4.0) == pytest.approx(10.5)   # interpolated window start
    assert len(h._hist) <= 4                               # only ~2 T_s of history kept


def test_reset_and_validation():
    h = DynamicHorizon(t_max=20.0, t_min=5.0, gain=1.0)
    h.update(0.0, np.zeros(2), True)
    h.update(1.0, np.array([1.0, 0.0]), True)
    h.update(2.0, np.array([10.0, 0.0]), True)
    assert h.horizon == pytest.approx(12.0)
    h.reset()
    assert h.horizon == 20.0
    with pytest.raises(ValueError):
        DynamicHorizon(t_max=5.0, t_min=10.0)
