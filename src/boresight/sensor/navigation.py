"""Navigation errors as they are: the slowly varying error of the own pose an INS/GNSS reports.

A GNSS-aided MEMS INS does not report its pose with a fresh, independent error every camera
frame. Its position error follows the GNSS solution's, which is correlated over minutes
(atmospheric delays, multipath, orbit and clock errors), and its attitude error follows the
gyro biases and the alignment the filter has converged to, plus the residual mounting error of
the camera against the IMU: biases that wander over tens of seconds to minutes, with a small
white part from vibration and frame-time jitter on top. Each axis is modelled as a first-order
Gauss-Markov process plus white noise (:class:`~boresight.camera.PoseErrorModel`).

:class:`NavigationErrors` is the Gauss-Markov part of the world's navigation error, sampled on
the camera's frame clock from its own seeded generator: a pure function of the frame index, so
a setup flies the same run again without a reset, and the errors do not depend on what else
draws randomness. The white part is drawn by the detector, frame by frame
(:class:`~boresight.sensor.detector.DetectionModel`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from boresight.camera import PoseErrorModel

__all__ = ["NavigationErrors"]

_BLOCK = 1024  # frames drawn at a time


class NavigationErrors:
    """The Gauss-Markov (bias) part of the reported pose's error, frame by frame.

    Parameters
    ----------
    model : PoseErrorModel
        Per-axis bias standard deviations and correlation times (its white part is not used
        here).
    period_s : float
        Camera frame period [s]: frame ``k`` is at ``t = k period_s``.
    seed : int or sequence of int
        Seed of the generator the bias sequence is drawn from.

    Notes
    -----
    The bias starts in its stationary distribution, ``b_0 ~ N(0, sigma^2)``, and follows
    ``b_{k+1} = phi b_k + sqrt(1 - phi^2) sigma n_k``, ``phi = exp(-period / tau)`` (the exact
    discretisation: any ``tau``, any period). Frames are drawn in blocks in frame order, so
    ``bias(k)`` does not depend on the order in which frames are asked for.
    """

    def __init__(self, model: PoseErrorModel, period_s: float,
                 seed: int | tuple[int, ...] = 0) -> None:
        if not period_s > 0.0:
            raise ValueError(f"frame period must be > 0, got {period_s!r}")
        self.model = model
        self.period_s = float(period_s)
        self.seed = seed
        self._sigma = np.asarray(model.bias_sigma)
        self._phi = model.bias_correlation(self.period_s)
        self._drive = self._sigma * np.sqrt(1.0 - self._phi ** 2)
        self._rng = np.random.default_rng(seed)
        self._blocks: list[NDArray[np.float64]] = []

    def bias(self, k: int) -> NDArray[np.float64]:
        """The bias ``(dn, de, dd [m], droll, dpitch, dyaw [rad])`` at frame ``k >= 0``."""
        if k < 0:
            raise ValueError(f"frame index must be >= 0, got {k}")
        while k >= _BLOCK * len(self._blocks):
            self._extend()
        return self._blocks[k // _BLOCK][k % _BLOCK].copy()

    def at(self, t: float) -> NDArray[np.float64]:
        """The bias at the frame nearest to time ``t >= 0`` [s]."""
        return self.bias(int(math.floor(t / self.period_s + 0.5)))

    def sample(self, n: int) -> NDArray[np.float64]:
        """Frames ``0 .. n - 1``, shape ``(n, 6)``."""
        if n <= 0:
            return np.zeros((0, 6))
        self.bias(n - 1)
        return np.concatenate(self._blocks)[:n]

    def _extend(self) -> None:
        import scipy.signal  # here: it costs ~1 s to import, and most runs have no nav errors

        n = self._rng.standard_normal((_BLOCK, 6))
        out = np.empty((_BLOCK, 6))
        for i in range(6):   # b_k = phi b_{k-1} + drive n_k, continuing the last block
            if not self._blocks:
                first = self._sigma[i] * n[0, i]
            else:
                first = self._phi[i] * self._blocks[-1][-1, i] + self._drive[i] * n[0, i]
            out[0, i] = first
            out[1:, i] = scipy.signal.lfilter(
                [self._drive[i]], [1.0, -self._phi[i]], n[1:, i],
                zi=[self._phi[i] * first])[0]
        self._blocks.append(out)
