"""Target state estimation (Sun & Pack §VI): EKF, UKF, a truth baseline, the process /
measurement / detection models, the sigma-point forecast for recapture and Table 1 errors."""

from boresight.estimation.base import Estimate, Estimator, Pose
from boresight.estimation.ekf import EKF
from boresight.estimation.evaluate import average_nees_bounds, estimation_errors, nees
from boresight.estimation.models import (
    Detection,
    DetectionModel,
    PixelMeasurementModel,
    ProcessModel,
    propagate,
    simulate_target,
)
from boresight.estimation.truth import TruthEstimator
from boresight.estimation.ukf import (
    UKF,
    MerweSigmaPoints,
    SigmaPointForecast,
    sigma_point_forecast,
)

__all__ = [
    "Estimate", "Estimator", "Pose", "EKF", "UKF", "MerweSigmaPoints", "TruthEstimator",
    "ProcessModel", "PixelMeasurementModel", "DetectionModel", "Detection", "propagate",
    "simulate_target", "SigmaPointForecast", "sigma_point_forecast", "estimation_errors",
    "nees", "average_nees_bounds",
]
