"""The predicted target the MPC plans against, and planning over its uncertainty (paper §VI):
the per-node target path, the "target lost" rule, the sigma points of the predicted
distribution and the widening of the reward with the prediction's spread.

**Whose prediction.** The planner keeps no model of the target of its own. The mean path is
the paper's §V prediction :func:`boresight.target.model.predict_constant_velocity` of the target
state -- the function the EKF's and UKF's process model steps with -- and the reward widens at
the rate of the estimate's speed and heading spread. When the estimate's filter predicts
manoeuvres (its predictor says ``manoeuvres``: the IMM), the sigma points of a lost target come
from its forecast (``estimate.forecast(times) -> Forecast`` with ``means (N, 4)``,
``covs (N, 4, 4)``, sigma-point ``positions (9, N, 2)`` and ``weights (9,)``, its mode mixture
included), and with ``RecaptureSettings.path = "forecast"`` so do the mean path and the spread,
node by node. Otherwise (the truth, the EKF and UKF, an estimate built by hand) the sigma points
are :func:`boresight.estimation.ukf.sigma_point_forecast` of the estimate under
``RecaptureSettings.process``.

Why the constant-velocity path is the default for the IMM too: planned against the mixture's
forecast mean, whose manoeuvre mode extrapolates the current turn, the aircraft kept a weaving
target in view less (`paper-sine`, `typical` sensing, 8 seeds: 0.924 against 0.959 on the
constant-velocity path of the same estimate), with more solver iterations per replan, while on a
stop-and-go target the two were alike (0.943 and 0.949).

The target counts as *lost* when recapture is on, the planner is given a filter's estimate, and
either no measurement has been taken in for more than ``after_s`` seconds (the estimate's
``t_measured``, kept frame by frame by the filter) while the position covariance trace
``P_nn + P_ee`` exceeds ``min_trace_m2``, or the trace exceeds ``trace_m2``, or it was never
measured (a cue). Then, over the nodes that end within ``horizon_s``, the
tracking reward of the mean is replaced by the expected visibility over the 9 sigma points at
the node end (``sum_i w_i sigma_i g_i``).

**How fast the target typically moves** (:class:`TypicalSpeed`) sets the reward's sharpness for
a slow target (``RewardSettings.tau_at``): its speed now or its low-pass, whichever is larger.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from boresight.estimation.base import Estimate
from boresight.estimation.ukf import sigma_point_forecast
from boresight.planning.mpc.layout import NodeTargets
from boresight.planning.mpc.settings import RecaptureSettings
from boresight.target import TargetState
from boresight.target.model import predict_constant_velocity

__all__ = ["TypicalSpeed", "is_lost", "node_targets", "oracle_targets", "sigma_positions",
           "tau_from_uncertainty"]


def is_lost(t: float, estimate: Estimate | None, s: RecaptureSettings) -> bool:
    """The "target lost" rule (module doc)."""
    if estimate is None or not s.enabled:
        return False
    trace = float(estimate.cov[0, 0] + estimate.cov[1, 1])
    if estimate.t_measured == -math.inf:      # a cue, never measured
        return True
    return (t - estimate.t_measured > s.after_s and trace > s.min_trace_m2) \
        or trace > s.trace_m2


def node_targets(t: float, bounds: np.ndarray, target: TargetState, estimate: Estimate | None,
                 s: RecaptureSettings, lost: bool, k_tau: float, fov: float,
                 height_m: float) -> NodeTargets:
    """The predicted target at the node boundaries ``t + bounds`` (``N + 1`` times from 0):
    positions at the node starts, velocities over the nodes (chords of the predicted path),
    the sigma points at the node ends while ``lost`` and the reward's widening (module doc)."""
    predictor = getattr(estimate, "predictor", None) if estimate is not None else None
    lens = np.diff(bounds)
    fc = None
    manoeuvres = bool(getattr(predictor, "manoeuvres", False))
    on_forecast = manoeuvres and s.path == "forecast"
    if on_forecast or (manoeuvres and lost):
        fc = estimate.forecast(max(t, estimate.t) + bounds)
    if on_forecast:
        path = np.asarray(fc.means, dtype=float)[:, :2]
    else:
        x = np.array([target.north, target.east, target.speed, target.heading])
        path = np.asarray(predict_constant_velocity(x, bounds), dtype=float)[:2].T
    vel = np.diff(path, axis=0) / lens[:, None]
    rho = np.where(bounds[1:] <= s.horizon_s + 1e-9, 1.0, 0.0) if lost else np.zeros(len(lens))
    sigma = weights = None
    if lost:
        if fc is None:
            sigma, weights = sigma_positions(t, bounds[1:], estimate, s)
        else:
            sigma = np.asarray(fc.positions, dtype=float)[:, 1:, :]
            weights = np.asarray(fc.weights, dtype=float)
    if on_forecast:                      # the forecast's own spread, node by node
        tr = np.array([float(P[0, 0] + P[1, 1]) for P in fc.covs])
        extra = k_tau * math.sin(fov / 2.0) * np.sqrt(np.maximum(tr - tr[0], 0.0)) \
            / max(height_m, 10.0)
        return NodeTargets(path[:-1], vel, target.down, extra[:-1], rho, sigma, weights)
    rate = tau_from_uncertainty(k_tau, fov, height_m, estimate)
    return NodeTargets(path[:-1], vel, target.down, np.zeros(len(lens)), rho, sigma, weights,
                       tau_rate_extra=rate)


def oracle_targets(truth: Callable[[float], TargetState], t: float, bounds: np.ndarray,
                   path: NodeTargets) -> NodeTargets:
    """``path`` with the target's true future in place of its prediction: positions at the node
    starts ``t + bounds[:-1]`` and velocities over the nodes (chords), from the motion's
    ``truth(t) -> TargetState`` (``planner.mpc.target_path: oracle``, a diagnostic: what the
    planner would keep with a perfect prediction)."""
    pos = np.array([[s.north, s.east] for s in (truth(t + float(b)) for b in bounds)])
    return dataclasses.replace(path, pos=pos[:-1], vel=np.diff(pos, axis=0)
                               / np.diff(bounds)[:, None])


def sigma_positions(t: float, node_ends: np.ndarray, estimate: Estimate,
                    s: RecaptureSettings) -> tuple[np.ndarray, np.ndarray]:
    """Ground positions ``(9, N, 2)`` of the sigma points of the predicted target
    distribution at the node ends ``t + node_ends`` and their weights ``(9,)`` (the path
    without the filter's forecast)."""
    t0 = max(t, estimate.t)
    fc = sigma_point_forecast(estimate, np.r_[t0, t0 + node_ends], s.process)
    return np.asarray(fc.positions)[:, 1:, :], np.asarray(fc.weights)


def tau_from_uncertainty(k: float, fov: float, height_m: float,
                         estimate: Estimate | None) -> float:
    """Extra growth of tau along the horizon [1/s] from the estimate's speed and heading
    uncertainty: the predicted target's spread grows at ``sqrt((v s_psi)^2 + s_v^2)`` m/s,
    seen from the aircraft's height ``h`` that is an angle rate, about ``sin(mu/2)`` times it
    in ``cos xi`` units; times ``k``. (With the filter's forecast, the spread is read from its
    covariances instead, :func:`node_targets`.)"""
    if k <= 0.0 or estimate is None:
        return 0.0
    P, v = np.asarray(estimate.cov), float(estimate.mean[2])
    rate = math.sqrt((v**2) * max(P[3, 3], 0.0) + max(P[2, 2], 0.0))
    return k * math.sin(fov / 2.0) * rate / max(height_m, 10.0)


def speed_through_air(speed: float, heading: float, wind: np.ndarray | None) -> float:
    """The target's horizontal speed relative to the air mass (its ground speed in still air):
    the aircraft turns in the air mass, so a target carried along by the wind is, for the
    turn-backs, a slow one -- 5 m/s with a 5-m/s wind behind it is a target standing still."""
    if wind is None:
        return float(speed)
    return math.hypot(speed * math.cos(heading) - float(wind[0]),
                      speed * math.sin(heading) - float(wind[1]))


class TypicalSpeed:
    """The target's speed now or its low-pass over ``window_s``, whichever is larger: what sets
    a slow target's sharper reward (``RewardSettings.tau_at``) -- a target that only pauses, as
    a car at a junction, keeps the moving target's. Called once per replan with the target's
    speed through the air (:func:`speed_through_air`)."""

    def __init__(self, window_s: float) -> None:
        self.window_s, self.avg, self.t = window_s, None, -math.inf

    def __call__(self, t: float, speed: float) -> float:
        if self.avg is None:
            avg = speed
        else:
            a = min(max(t - self.t, 0.0) / self.window_s, 1.0)
            avg = self.avg + a * (speed - self.avg)
        self.avg, self.t = avg, t
        return max(speed, avg)
