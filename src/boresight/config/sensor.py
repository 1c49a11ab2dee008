"""The sensor block: the simulated camera's frames, the detector (pixel noise, detection
probability, false alarms), the navigation error of the own pose it reports, and the ground
cover of the world.

``sensor.profile`` names a documented set of these values (:data:`PROFILES`); any ``sensor.*``
field given explicitly overrides the profile's value. The profile is resolved when the settings
are read, so a scenario written back out (``to_yaml``) holds the values that flew.

Profiles
--------
``ideal``
    2-px pixel noise and nothing else: the paper's clean world (the default; the paper
    scenarios are measured with it).
``typical``
    A small UAV with a GNSS-aided MEMS INS and a daylight HD camera. Pixel noise 3 px; on the
    optical axis at short range 90 % of the frames detect the target, 70 % of that on the rim of
    the cone, half at 900 m slant range (Johnson-criteria range curve, exponent 4); 0.05 false
    alarms per frame (one every 2 s at 10 Hz), in view or not. Navigation error: GNSS position
    bias 1.3 m per horizontal axis and 2.5 m vertically with a 1100-s correlation time, plus
    0.3 m white; attitude bias 0.2 deg in roll and pitch and 0.5 deg in yaw (INS attitude
    error and the residual camera-to-IMU misalignment) with a 60-s correlation time, plus
    0.05 deg white (vibration, frame-time jitter).
``poor``
    A low-cost autopilot (GNSS without augmentation, magnetometer heading) and a hazy scene:
    5 px; 70 % on axis, 50 % on the rim, half at 600 m; 0.2 false alarms per frame; position
    bias 2.1 m horizontal and 4 m vertical (1100 s) plus 0.5 m white; attitude bias 0.5 deg roll
    and pitch and 1.5 deg yaw (30 s) plus 0.1 deg white.

Where the navigation figures come from: single-frequency GNSS with SBAS is specified at
1.5-2.5 m CEP horizontally by receiver datasheets of the class small UAVs carry (u-blox M8 /
M9 / M10: 2.5 m CEP GPS alone, 1.5-2.0 m with SBAS and several constellations); CEP 1.5 m is
sigma = 1.5 / 1.1774 = 1.27 m per axis, 2.5 m is 2.1 m; vertical errors are 1.5-2 times the
horizontal ones. The GNSS error is correlated over minutes: Beard & McLain, *Small Unmanned
Aircraft: Theory and Practice* (Princeton, 2012), sec. 7.5, model it as a first-order
Gauss-Markov process with a 1100-s time constant, and Soundy et al., "Comparison of enhanced
noise model performance based on analysis of civilian GPS data", *Sensors* 20(21):6050
(2020), find single-frequency receivers' errors autocorrelated over minutes (an
Ornstein-Uhlenbeck process fits them better than white noise). GNSS-aided MEMS INS of the
VectorNav VN-200 / SBG Ellipse class are specified at about 0.1-0.2 deg roll and pitch and
0.3-0.5 deg heading in dynamic flight; a camera calibrated against its IMU keeps a few tenths
of a degree of misalignment. The INS error model (Gauss-Markov biases plus white noise) is the
textbook one, e.g. Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation
Systems* (2nd ed., 2013), ch. 4 and 14. These are figures of the class, not a measured unit.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, model_validator

from boresight.camera import Camera, PoseErrorModel
from boresight.config._base import Spec, default
from boresight.sensor import DetectionModel, NavigationErrors, Occlusion, Sensor

__all__ = ["SensorSpec", "OcclusionSpec", "PROFILES", "build_sensor", "pose_error_model"]


def _d(name: str):
    return default(DetectionModel, name)


#: the named sensing profiles: values of ``sensor.*`` fields (module doc); unnamed fields keep
#: their defaults, which are the ``ideal`` profile's
PROFILES: dict[str, dict[str, Any]] = {
    "ideal": {},
    "typical": {
        "sigma_px": 3.0, "p_miss": 0.1, "pd_edge": 0.7, "range_50_m": 900.0,
        "range_exponent": 4.0, "false_alarm_rate": 0.05,
        "nav_pos_bias_m": 1.3, "nav_alt_bias_m": 2.5, "nav_pos_tau_s": 1100.0,
        "sigma_pose_pos_m": 0.3, "nav_att_bias_deg": 0.2, "nav_yaw_bias_deg": 0.5,
        "nav_att_tau_s": 60.0, "sigma_pose_att_deg": 0.05,
    },
    "poor": {
        "sigma_px": 5.0, "p_miss": 0.3, "pd_edge": 0.5, "range_50_m": 600.0,
        "range_exponent": 4.0, "false_alarm_rate": 0.2,
        "nav_pos_bias_m": 2.1, "nav_alt_bias_m": 4.0, "nav_pos_tau_s": 1100.0,
        "sigma_pose_pos_m": 0.5, "nav_att_bias_deg": 0.5, "nav_yaw_bias_deg": 1.5,
        "nav_att_tau_s": 30.0, "sigma_pose_att_deg": 0.1,
    },
}


class SensorSpec(Spec):
    """What the camera and its detector deliver (the simulated world's side). The filter is
    told these figures (its measurement model uses the pixel noise and the navigation error
    statistics)."""

    profile: Literal["ideal", "typical", "poor"] = Field(
        "ideal", description="Named set of the values below (see the module doc); explicit "
        "fields override it.")
    frame_rate_hz: float = Field(10.0, gt=0, le=1000, description="Camera frames per second; "
                                 "the frame period must be a whole number of plant steps.")
    sigma_px: float = Field(_d("sigma_px"), ge=0, le=100, description="Pixel noise (1 sigma, "
                            "per axis).")
    p_miss: float = Field(_d("p_miss"), ge=0, le=1, description="Probability of no detection "
                          "on the optical axis at short range (the target in view, not "
                          "covered).")
    pd_edge: float = Field(_d("pd_edge"), ge=0, le=1, description="Detection probability on "
                           "the rim of the cone relative to the axis (cos^4 falloff).")
    range_50_m: float | None = Field(None, gt=0, le=1e5, description="Slant range at which "
                                     "the detection probability halves (null: no falloff).")
    range_exponent: float = Field(_d("range_exponent"), gt=0, le=20, description="Steepness "
                                  "of the range falloff (Johnson-criteria exponent).")
    false_alarm_rate: float = Field(_d("false_alarm_rate"), ge=0, lt=50, description="Mean "
                                    "number of false alarms per frame, in view or not.")
    p_clutter: float = Field(_d("p_clutter"), ge=0, le=1, description="Probability that a "
                             "frame with the target in view reports a random pixel instead "
                             "(also under cover).")
    sigma_pose_pos_m: float = Field(_d("sigma_pos_m"), ge=0, le=100,
                                    description="White part of the own-position error.")
    sigma_pose_att_deg: float = Field(round(math.degrees(_d("sigma_att_rad")), 9), ge=0, le=20,
                                      description="White part of the own-attitude error.")
    nav_pos_bias_m: float = Field(0.0, ge=0, le=100, description="Gauss-Markov position "
                                  "bias, 1 sigma per horizontal axis.")
    nav_alt_bias_m: float = Field(0.0, ge=0, le=100, description="Gauss-Markov bias of the "
                                  "down position, 1 sigma.")
    nav_pos_tau_s: float = Field(1100.0, gt=0, le=1e6, description="Correlation time of the "
                                 "position bias.")
    nav_att_bias_deg: float = Field(0.0, ge=0, le=20, description="Gauss-Markov bias of roll "
                                    "and pitch, 1 sigma.")
    nav_yaw_bias_deg: float = Field(0.0, ge=0, le=20, description="Gauss-Markov bias of yaw, "
                                    "1 sigma.")
    nav_att_tau_s: float = Field(60.0, gt=0, le=1e6, description="Correlation time of the "
                                 "attitude bias.")

    @model_validator(mode="before")
    @classmethod
    def _apply_profile(cls, data: Any) -> Any:
        profile = data.get("profile", "ideal") if isinstance(data, dict) else None
        if not isinstance(profile, str) or profile not in PROFILES:
            return data   # not a mapping, or an unknown profile: the field check reports it
        return {**PROFILES[data.get("profile", "ideal")], **data}


class OcclusionSpec(Spec):
    """Ground cover: a target inside this disc cannot be detected, although in view."""

    north_m: float = Field(..., ge=-1e5, le=1e5)
    east_m: float = Field(..., ge=-1e5, le=1e5)
    radius_m: float = Field(..., gt=0, le=1e4)


def pose_error_model(spec: SensorSpec) -> PoseErrorModel:
    """The navigation error statistics of the sensor block (the world draws them, the filter is
    told them)."""
    rad = math.radians
    return PoseErrorModel.ins(
        pos_bias_m=spec.nav_pos_bias_m, alt_bias_m=spec.nav_alt_bias_m,
        att_bias_rad=rad(spec.nav_att_bias_deg), yaw_bias_rad=rad(spec.nav_yaw_bias_deg),
        pos_tau_s=spec.nav_pos_tau_s, att_tau_s=spec.nav_att_tau_s,
        pos_white_m=spec.sigma_pose_pos_m, att_white_rad=rad(spec.sigma_pose_att_deg))


def build_sensor(spec: SensorSpec, occlusions: list[OcclusionSpec], camera: Camera,
                 seed: int = 0) -> Sensor:
    """The world's camera; the navigation bias is drawn from its own generator seeded by
    ``(seed, 2)`` (the scenario's seed)."""
    detection = DetectionModel(
        camera, sigma_px=spec.sigma_px, p_miss=spec.p_miss, p_clutter=spec.p_clutter,
        sigma_pos_m=spec.sigma_pose_pos_m, sigma_att_rad=math.radians(spec.sigma_pose_att_deg),
        pd_edge=spec.pd_edge, range_50_m=spec.range_50_m or math.inf,
        range_exponent=spec.range_exponent, false_alarm_rate=spec.false_alarm_rate)
    cover = tuple(Occlusion(o.north_m, o.east_m, o.radius_m) for o in occlusions)
    period = 1.0 / spec.frame_rate_hz
    errors = pose_error_model(spec)
    nav = NavigationErrors(errors, period, (seed, 2)) if errors.has_bias else None
    return Sensor(detection, period, cover, nav)
