"""Extended Kalman filter for the §VI target model (Sun & Pack §VI, Fig. 5, Table 1).

Prediction linearises :func:`~boresight.estimation.models.propagate` (``u = 0``); the update
linearises the pixel projection (and, with pose-bias states, its derivative by the pose). Both
Jacobians are available analytically or from CasADi's automatic differentiation of the very same
model functions (``jacobians=``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from boresight.estimation.base import (
    MEAS_DIM,
    STATE_DIM,
    FloatArray,
    KalmanEstimator,
    Pose,
    _Innovation,
)
from boresight.estimation.linalg import block_diag2
from boresight.estimation.models import PixelMeasurementModel, ProcessModel

__all__ = ["EKF"]


class EKF(KalmanEstimator):
    """Extended Kalman filter with Joseph-form covariance update.

    Parameters
    ----------
    process : ProcessModel
        Target motion and process noise.
    measurement : PixelMeasurementModel
        Pixel measurement model.
    jacobians : {"analytic", "casadi"}, default "analytic"
        Where ``F = df/dx`` and ``H = dh/dx`` come from.
    gate_probability, mean, cov, t :
        See :class:`~boresight.estimation.base.KalmanEstimator`.

    Notes
    -----
    Predict: ``x = f(x)``, ``P = F P F^T + Q``. Update: ``S = H P H^T + R``,
    ``K = P H^T S^-1``, ``x = x + K y`` (heading wrapped) and the Joseph form
    ``P = (I - K H) P (I - K H)^T + K R K^T``, which stays symmetric positive definite.
    """

    def __init__(self, process: ProcessModel, measurement: PixelMeasurementModel, *,
                 jacobians: Literal["analytic", "casadi"] = "analytic",
                 gate_probability: float | None = 0.997, mean: ArrayLike | None = None,
                 cov: ArrayLike | None = None, t: float = 0.0) -> None:
        if jacobians not in ("analytic", "casadi"):
            raise ValueError(f"jacobians must be 'analytic' or 'casadi', got {jacobians!r}")
        self.jacobians = jacobians
        super().__init__(process, measurement, gate_probability=gate_probability, mean=mean,
                         cov=cov, t=t)

    def _predict(self, mean: FloatArray, cov: FloatArray, dt: float
                 ) -> tuple[FloatArray, FloatArray]:
        p, nk = self.process, self.nk
        kin = mean[:nk]
        F = p.F(kin, dt) if self.jacobians == "analytic" else p.F_casadi(kin, dt)
        if self.bias.m:
            F = block_diag2(F, np.diag(self.bias.phi(dt)))
        return self.f_full(mean, dt), F @ cov @ F.T + self.Q_full(mean, dt)

    def _innovation(self, mean: FloatArray, cov: FloatArray, pose: Pose) -> _Innovation | None:
        m, nk = self.measurement, self.nk
        pose_c = m.corrected(pose, mean, nk, self.bias)
        z_pred = m.h(mean[:STATE_DIM], pose_c)
        if z_pred is None:  # the mean is behind the camera: no linearisation point
            return None
        kin = mean[:STATE_DIM]
        H = np.zeros((MEAS_DIM, self.n))
        H[:, :STATE_DIM] = m.H(kin, pose_c) if self.jacobians == "analytic" \
            else m.H_casadi(kin, pose_c)
        if self.bias.m:  # h(x, pose - b): dh/db = -dh/dpose
            H[:, nk:] = -m.pose_jacobian(kin, pose_c)[:, list(self.bias.axes)]
        R = m.R(kin, pose_c)
        return _Innovation(np.asarray(z_pred, float), H @ cov @ H.T + R, cov @ H.T,
                           {"H": H, "R": R})

    def _posterior_cov(self, cov: FloatArray, K: FloatArray, inn: _Innovation) -> FloatArray:
        IKH = np.eye(self.n) - K @ inn.extra["H"]
        return IKH @ cov @ IKH.T + K @ inn.extra["R"] @ K.T
