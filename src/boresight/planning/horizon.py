"""Look-ahead horizon policies for the receding-horizon planner (Sun & Pack §V, eq. 27, Fig. 4).

Eq. 27, at replanning instant ``t_k`` with replanning period ``T_s``::

    T_hor(t_k) = T_hor(t_{k-1}) - k [d(t_k - T_s, t_k) - d(t_k - 2 T_s, t_k - T_s)]   if s = 1
    T_hor(t_k) = T_hor^max                                                            if s = 0

with ``d(t1, t2)`` the distance travelled by the (estimated) target over ``[t1, t2]``: a
target that covers more ground than in the previous cycle shortens the horizon, a lost target
resets it to the maximum. The result is clipped to ``[T_min, T_max]``.

``d`` is the path length of the polyline through the target positions passed to
:meth:`DynamicHorizon.update`, with linear interpolation of the cumulative length at the window
ends, so it is exact for updates every ``T_s`` and sensible for any other spacing. While fewer
than two full windows of history exist, the bracket is taken as 0 (the horizon is kept).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = ["HorizonPolicy", "FixedHorizon", "DynamicHorizon"]


class HorizonPolicy(Protocol):
    """``update(t, target_pos_ne, seen) -> T_hor`` once per replan; ``horizon`` is the last."""

    horizon: float
    t_max: float

    def update(self, t: float, target_pos_ne: np.ndarray, seen: bool) -> float: ...

    def reset(self) -> None: ...


@dataclass
class FixedHorizon:
    """A constant look-ahead ``T`` [s]."""

    T: float = 20.0

    def __post_init__(self) -> None:
        if not self.T > 0.0:
            raise ValueError(f"horizon must be > 0, got {self.T!r}")

    @property
    def horizon(self) -> float:
        return self.T

    @property
    def t_max(self) -> float:
        return self.T

    def update(self, t: float, target_pos_ne: np.ndarray, seen: bool) -> float:
        return self.T

    def reset(self) -> None:
        return None


@dataclass
class DynamicHorizon:
    """Eq. 27 / Fig. 4 horizon rule.

    Parameters
    ----------
    t_max, t_min : bounds of the horizon [s]; ``T_hor^max = t_max`` is used when not seen.
    gain : eq. 27's positive gain ``k`` [s/m].
    period : replanning period ``T_s`` [s] that defines the two distance windows.
    t_init : horizon before the first update (default ``t_max``).
    """

    t_max: float = 20.0
    t_min: float = 10.0
    gain: float = 1.0
    period: float = 1.0
    t_init: float | None = None
    horizon: float = field(init=False)
    last_bracket: float = field(init=False, default=0.0)
    _hist: deque = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (0.0 < self.t_min <= self.t_max):
            raise ValueError("need 0 < t_min <= t_max")
        if self.gain < 0.0 or self.period <= 0.0:
            raise ValueError("gain must be >= 0 and period > 0")
        self.reset()

    def reset(self) -> None:
        self.horizon = float(self.t_max if self.t_init is None else self.t_init)
        self.last_bracket = 0.0
        self._hist = deque()

    # --- distance travelled, d(t1, t2) ------------------------------------------------------
    def distance(self, t1: float, t2: float) -> float:
        """Target path length over ``[t1, t2]`` from the stored positions [m] (nan if unknown)."""
        if len(self._hist) < 2:
            return math.nan
        ts = np.array([h[0] for h in self._hist])
        ps = np.array([h[1] for h in self._hist])
        if t1 < ts[0] - 1e-9 or t2 > ts[-1] + 1e-9:
            return math.nan
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ps, axis=0).T))])
        return float(np.interp(t2, ts, cum) - np.interp(t1, ts, cum))

    def update(self, t: float, target_pos_ne: np.ndarray, seen: bool) -> float:
        """Record the target position at ``t`` and return ``T_hor(t_k)`` (eq. 27, clipped)."""
        p = np.asarray(target_pos_ne, dtype=float)[:2]
        self._hist.append((float(t), p.copy()))
        while len(self._hist) > 2 and self._hist[1][0] <= t - 2.0 * self.period - 1e-9:
            self._hist.popleft()
        if not seen:
            self.last_bracket = 0.0
            self.horizon = float(self.t_max)
            return self.horizon
        Ts = self.period
        d_now = self.distance(t - Ts, t)
        d_prev = self.distance(t - 2.0 * Ts, t - Ts)
        bracket = d_now - d_prev if math.isfinite(d_now) and math.isfinite(d_prev) else 0.0
        self.last_bracket = bracket
        self.horizon = float(np.clip(self.horizon - self.gain * bracket, self.t_min, self.t_max))
        return self.horizon
