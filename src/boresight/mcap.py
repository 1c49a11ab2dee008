"""A run as an MCAP file for Foxglove: JSON messages under Foxglove's standard schema names,
so the file opens in Foxglove with no set-up (``pip install 'boresight[mcap]'``).

Frames: ``world`` (east, north, up, for the 3-D panel) > ``ned`` (the run's frame) > ``uav``
(body: x forward, y right, z down) > ``camera`` (the paper's camera frame, eq. 9: z along the
optical axis, x right and y down the image, which is Foxglove's camera convention). Times are
the run's seconds from 0.

Each channel's message holds everything of its kind at that instant (all transforms, all
entities of a scene channel), so a viewer that jumps to a time and shows the last message of
each channel shows the whole scene.

=====================  =========================  ==============================================
channel                schema                     content
=====================  =========================  ==============================================
``/tf``                foxglove.FrameTransforms   world>ned (fixed), ned>uav (the pose),
                                                  uav>camera (the mount, eqs. 8-9), together
``/uav/pose``          foxglove.PoseInFrame       aircraft position and attitude in ``ned``
``/target/truth``      foxglove.PoseInFrame       target position, heading as yaw
``/target/estimate``   foxglove.PoseInFrame       the filter's mean at each camera frame
``/scene``             foxglove.SceneUpdate       footprint, cone edge (frustum), line of sight,
                                                  target
``/scene/paths``       foxglove.SceneUpdate       the whole paths of the aircraft and the target
``/scene/estimate``    foxglove.SceneUpdate       the estimate's 2-sigma ellipse
``/plan/path``         foxglove.PosesInFrame      the planner's predicted path at each replan
``/camera/calibration``  foxglove.CameraCalibration  pinhole ``K`` of the camera
``/camera/image``      foxglove.CompressedImage   a blank frame of the camera's size (a canvas)
``/camera/annotations``  foxglove.ImageAnnotations  cone edge, ground grid, the target's pixel
                                                  and track, the detections
``/boresight/state``   boresight.State            xi, mu/2, in view, roll, altitude, airspeed
``/boresight/frame``   boresight.Frame            detection kind, pixel, estimate error, 2-sigma
``/boresight/replan``  boresight.Replan           solve time, status, horizon
=====================  =========================  ==============================================
"""

from __future__ import annotations

import base64
import json
import math
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

import boresight.view as view
from boresight.frames import R_bv, R_cg
from boresight.io import atomic_file
from boresight.report_data import sample_index
from boresight.sensor import DETECTION_KINDS
from boresight.sim.record import Run

__all__ = ["write_mcap", "CHANNELS", "quaternion"]

_Q_WORLD_NED = {"x": math.sqrt(0.5), "y": math.sqrt(0.5), "z": 0.0, "w": 0.0}  # (n,e,d)->(e,n,u)


def quaternion(R: np.ndarray) -> dict[str, float]:
    """The unit quaternion ``{x, y, z, w}`` of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    i = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if i == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    elif i == 1:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = ((R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s)
    elif i == 2:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = ((R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = ((R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s)
    w, x, y, z = q
    return {"x": x, "y": y, "z": z, "w": w}


# --- JSON schemas (the fields boresight writes) -------------------------------------------
def _obj(props: dict[str, Any], title: str | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": props}
    if title:
        out["title"] = title
    return out


_NUM, _INT, _STR, _BOOL = ({"type": "number"}, {"type": "integer"}, {"type": "string"},
                           {"type": "boolean"})
_TIME = _obj({"sec": _INT, "nsec": _INT}, "time")
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM}, "foxglove.Vector3")
_PT2 = _obj({"x": _NUM, "y": _NUM}, "foxglove.Point2")
_QUAT = _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM}, "foxglove.Quaternion")
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM}, "foxglove.Color")
_POSE = _obj({"position": _VEC3, "orientation": _QUAT}, "foxglove.Pose")
_ARR = lambda item: {"type": "array", "items": item}  # noqa: E731
_LINE = _obj({"type": _INT, "pose": _POSE, "thickness": _NUM, "scale_invariant": _BOOL,
              "points": _ARR(_VEC3), "color": _COLOR, "colors": _ARR(_COLOR),
              "indices": _ARR(_INT)}, "foxglove.LinePrimitive")
_SHAPE = _obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})
_ENTITY = _obj({"timestamp": _TIME, "frame_id": _STR, "id": _STR,
                "lifetime": _obj({"sec": _INT, "nsec": _INT}, "duration"),
                "frame_locked": _BOOL, "lines": _ARR(_LINE), "spheres": _ARR(_SHAPE),
                "cubes": _ARR(_SHAPE)}, "foxglove.SceneEntity")
_POINTS_ANN = _obj({"timestamp": _TIME, "type": _INT, "points": _ARR(_PT2),
                    "outline_color": _COLOR, "outline_colors": _ARR(_COLOR),
                    "fill_color": _COLOR, "thickness": _NUM},
                   "foxglove.PointsAnnotation")
_CIRCLE_ANN = _obj({"timestamp": _TIME, "position": _PT2, "diameter": _NUM, "thickness": _NUM,
                    "fill_color": _COLOR, "outline_color": _COLOR}, "foxglove.CircleAnnotation")
_TEXT_ANN = _obj({"timestamp": _TIME, "position": _PT2, "text": _STR, "font_size": _NUM,
                  "text_color": _COLOR, "background_color": _COLOR},
                 "foxglove.TextAnnotation")
_IN_FRAME = {"timestamp": _TIME, "frame_id": _STR}
_TRANSFORM = _obj({"timestamp": _TIME, "parent_frame_id": _STR, "child_frame_id": _STR,
                   "translation": _VEC3, "rotation": _QUAT}, "foxglove.FrameTransform")
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransforms": _obj({"transforms": _ARR(_TRANSFORM)}),
    "foxglove.PoseInFrame": _obj({**_IN_FRAME, "pose": _POSE}),
    "foxglove.PosesInFrame": _obj({**_IN_FRAME, "poses": _ARR(_POSE)}),
    "foxglove.SceneUpdate": _obj({"deletions": _ARR(_obj({"timestamp": _TIME, "type": _INT,
                                                          "id": _STR})),
                                  "entities": _ARR(_ENTITY)}),
    "foxglove.CameraCalibration": _obj({**_IN_FRAME, "width": _INT, "height": _INT,
                                        "distortion_model": _STR, "D": _ARR(_NUM),
                                        "K": _ARR(_NUM), "R": _ARR(_NUM), "P": _ARR(_NUM)}),
    "foxglove.CompressedImage": _obj({**_IN_FRAME, "data": {"type": "string",
                                                            "contentEncoding": "base64"},
                                      "format": _STR}),
    "foxglove.ImageAnnotations": _obj({"circles": _ARR(_CIRCLE_ANN),
                                       "points": _ARR(_POINTS_ANN), "texts": _ARR(_TEXT_ANN)}),
    # an undefined value (no detection's pixel, no horizon yet) is null under a plain "number":
    # a list of types makes some viewers drop the whole channel
    "boresight.State": _obj({k: _NUM for k in (
        "t_s", "xi_deg", "half_fov_deg", "in_view", "roll_deg", "pitch_deg", "yaw_deg",
        "altitude_m", "airspeed_mps", "horizon_s", "ground_distance_m")}),
    "boresight.Frame": _obj({"t_s": _NUM, "kind": _STR, "accepted": _INT, "u_px": _NUM,
                             "v_px": _NUM, "error_north_m": _NUM, "error_east_m": _NUM,
                             "sigma2_north_m": _NUM, "sigma2_east_m": _NUM, "nis": _NUM}),
    "boresight.Replan": _obj({"t_s": _NUM, "time_ms": _NUM, "iterations": _NUM,
                              "status": _STR, "success": _BOOL, "fallback": _BOOL,
                              "horizon_s": _NUM}),
}
#: channel -> schema name
CHANNELS = {
    "/tf": "foxglove.FrameTransforms", "/uav/pose": "foxglove.PoseInFrame",
    "/target/truth": "foxglove.PoseInFrame", "/target/estimate": "foxglove.PoseInFrame",
    "/scene": "foxglove.SceneUpdate", "/scene/paths": "foxglove.SceneUpdate",
    "/scene/estimate": "foxglove.SceneUpdate", "/plan/path": "foxglove.PosesInFrame",
    "/camera/calibration": "foxglove.CameraCalibration",
    "/camera/image": "foxglove.CompressedImage",
    "/camera/annotations": "foxglove.ImageAnnotations", "/boresight/state": "boresight.State",
    "/boresight/frame": "boresight.Frame", "/boresight/replan": "boresight.Replan",
}


# --- message pieces -------------------------------------------------------------------------
def _stamp(t: float) -> dict[str, int]:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _v3(p) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def _rgba(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ORIGIN = {"position": _v3((0, 0, 0)), "orientation": _IDENTITY}
RED, GREEN, GREY, BLACK = (_rgba(0.84, 0.15, 0.16), _rgba(0.17, 0.63, 0.17),
                           _rgba(0.5, 0.5, 0.5), _rgba(0, 0, 0))


def _line(kind: int, pts, color, width: float = 2.0) -> dict[str, Any]:
    """A LinePrimitive: kind 0 strip, 1 loop, 2 list; width in pixels."""
    return {"type": kind, "pose": _ORIGIN, "thickness": width, "scale_invariant": True,
            "points": [_v3(p) for p in pts], "color": color}


def _entity(t: float, eid: str, **prims: Any) -> dict[str, Any]:
    return {"timestamp": _stamp(t), "frame_id": "ned", "id": eid,
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, **prims}


def _blank_png(width: int, height: int, grey: int = 228) -> bytes:
    """A uniform 8-bit grey PNG (so the Image panel has a canvas of the camera's size)."""
    def chunk(tag: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    rows = (b"\x00" + bytes([grey]) * width) * height
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0,
                                                               0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b""))


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _static(run: Run) -> list[tuple[float, str, Any]]:
    """The whole paths, once at the start on their own channel (they stay until replaced)."""
    x, tg = run.x, run.target
    step = max(1, len(run.t) // 2000)
    return [(0.0, "/scene/paths", {"deletions": [], "entities": [
        _entity(0.0, "uav_path", lines=[_line(0, x[::step, 0:3], _rgba(0.12, 0.47, 0.71, 0.35),
                                              1.0)]),
        _entity(0.0, "target_track", lines=[_line(0, tg[::step, 0:3], _rgba(0.84, 0.15, 0.16,
                                                                             0.35), 1.0)])]})]


def _pose_messages(run: Run, k: int, reach: float) -> list[tuple]:
    """What changes every sample: the transforms, poses, the cone on the ground, the state."""
    cam, t = run.info.camera, float(run.t[k])
    x, tg = run.x[k], run.target[k]
    stamp = _stamp(t)
    q_uav = quaternion(np.asarray(R_bv(x[6], x[7], x[8]), dtype=float))
    q_cam = quaternion(np.asarray(cam.mount.R_gb(), float) @ np.asarray(R_cg(), float))
    tf = [("world", "ned", _v3((0, 0, 0)), _Q_WORLD_NED), ("ned", "uav", _v3(x[0:3]), q_uav),
          ("uav", "camera", _v3((0, 0, 0)), q_cam)]
    out: list[tuple] = [(t, "/tf", {"transforms": [
        {"timestamp": stamp, "parent_frame_id": a, "child_frame_id": b, "translation": tr,
         "rotation": q} for a, b, tr, q in tf]})]
    out.append((t, "/uav/pose", {"timestamp": stamp, "frame_id": "ned",
                                 "pose": {"position": _v3(x[0:3]), "orientation": q_uav}}))
    q_tgt = quaternion(np.asarray(R_bv(0.0, 0.0, tg[4]), dtype=float))
    out.append((t, "/target/truth", {"timestamp": stamp, "frame_id": "ned", "pose": {
        "position": _v3(tg[0:3]), "orientation": q_tgt}}))
    seen = bool(run.visible[k])
    poly = view.footprint(x[0:3], x[6:9], cam, 24, max_range=reach)
    ground = np.column_stack([poly, np.zeros(len(poly))])
    frustum = [p for g in ground[::3] for p in (x[0:3], g)]   # the cone's edge rays
    out.append((t, "/scene", {"deletions": [], "entities": [
        _entity(t, "footprint", lines=[_line(1, ground, GREEN if seen else GREY, 2.5)]),
        _entity(t, "frustum", lines=[_line(2, frustum, _rgba(0.17, 0.63, 0.17, 0.5), 1.0)]),
        _entity(t, "line_of_sight", lines=[_line(0, [x[0:3], tg[0:3]],
                                                 GREEN if seen else GREY, 1.5)]),
        _entity(t, "target", cubes=[{"pose": {"position": _v3(tg[0:3]), "orientation": q_tgt},
                                     "size": _v3((8, 4, 2)), "color": RED}])]}))
    gd = run.ground_distance[k]
    out.append((t, "/boresight/state", {
        "t_s": t, "xi_deg": math.degrees(run.xi[k]), "half_fov_deg": math.degrees(cam.fov / 2),
        "in_view": int(seen), "roll_deg": math.degrees(x[6]), "pitch_deg": math.degrees(x[7]),
        "yaw_deg": math.degrees(x[8]), "altitude_m": -float(x[2]),
        "airspeed_mps": float(np.linalg.norm(x[3:6])), "horizon_s": _finite(run.horizon[k]),
        "ground_distance_m": _finite(gd)}))
    return out


def _annotations(run: Run, t: float, k: int, pix: np.ndarray, seg: np.ndarray,
                 det: tuple[float, float, str] | None) -> dict[str, Any]:
    cam, stamp = run.info.camera, _stamp(t)
    cx, cy, r = view.fov_circle_px(cam)
    lo = max(0, k - int(round(5.0 / run.info.dt)))
    track = [{"x": float(u), "y": float(v)} for u, v in pix[lo:k + 1] if np.isfinite(u)]
    seen = bool(run.visible[k])
    points = [{"timestamp": stamp, "type": 4, "points": [{"x": float(a), "y": float(b)} for a, b
                                                         in seg.reshape(-1, 2)],
               "outline_color": _rgba(0.45, 0.45, 0.45), "outline_colors": [],
               "thickness": 1.0}]
    if len(track) > 1:
        points.append({"timestamp": stamp, "type": 3, "points": track,
                       "outline_color": _rgba(0.84, 0.15, 0.16, 0.6), "outline_colors": [],
                       "thickness": 2.0})
    circles = [{"timestamp": stamp, "position": {"x": cx, "y": cy}, "diameter": 2 * r,
                "thickness": 3.0, "fill_color": _rgba(0, 0, 0, 0),
                "outline_color": GREEN if seen else GREY}]
    if np.isfinite(pix[k, 0]):
        circles.append({"timestamp": stamp, "position": {"x": float(pix[k, 0]),
                                                          "y": float(pix[k, 1])},
                        "diameter": 18.0, "thickness": 2.0, "fill_color": _rgba(0, 0, 0, 0),
                        "outline_color": RED})
    texts = []
    if det is not None:
        u, v, kind = det
        points.append({"timestamp": stamp, "type": 1, "points": [{"x": u, "y": v}],
                       "outline_color": BLACK, "outline_colors": [], "fill_color": BLACK,
                       "thickness": 8.0})
        texts.append({"timestamp": stamp, "position": {"x": u + 10, "y": v - 10}, "text": kind,
                      "font_size": 14.0, "text_color": BLACK,
                      "background_color": _rgba(1, 1, 1, 0.6)})
    return {"circles": circles, "points": points, "texts": texts}


def _camera_messages(run: Run, pix: np.ndarray, spacing: float, reach: float) -> list[tuple]:
    """Per camera frame: calibration, a blank image, the annotations, the estimate."""
    f, cam = run.frames, run.info.camera
    if f is None:
        return []
    cx, cy = cam.principal_point
    fpx = cam.focal_px
    png = _blank_png(cam.width_px, cam.height_px)
    png64 = base64.b64encode(png).decode()
    z = f.z if f.z is not None else np.full((f.t.size, 2), np.nan)
    out: list[tuple] = []
    ks = [int(min(round(t / run.info.dt), len(run.t) - 1)) for t in f.t.tolist()]
    segs = view.ground_grids_px(run.x[ks, 0:3], run.x[ks, 6:9], cam, spacing, reach)
    for i, t in enumerate(f.t.tolist()):
        k = ks[i]
        stamp = _stamp(t)
        out.append((t, "/camera/calibration", {
            "timestamp": stamp, "frame_id": "camera", "width": cam.width_px,
            "height": cam.height_px, "distortion_model": "plumb_bob", "D": [0.0] * 5,
            "K": [fpx, 0, cx, 0, fpx, cy, 0, 0, 1], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1],
            "P": [fpx, 0, cx, 0, 0, fpx, cy, 0, 0, 0, 1, 0]}))
        out.append((t, "/camera/image", {"timestamp": stamp, "frame_id": "camera",
                                         "data": png64, "format": "png"}))
        kind = DETECTION_KINDS[int(f.kind[i])]
        det = (float(z[i, 0]), float(z[i, 1]), kind) if np.isfinite(z[i, 0]) else None
        out.append((t, "/camera/annotations", _annotations(run, t, k, pix, segs[i], det)))
        err = f.mean[i, 0:2] - f.truth[i, 0:2]
        sd = np.sqrt(np.maximum(np.diag(f.cov[i])[0:2], 0.0))
        out.append((t, "/boresight/frame", {
            "t_s": t, "kind": kind, "accepted": int(f.accepted[i]),
            "u_px": _finite(z[i, 0]), "v_px": _finite(z[i, 1]),
            "error_north_m": float(err[0]), "error_east_m": float(err[1]),
            "sigma2_north_m": 2 * float(sd[0]), "sigma2_east_m": 2 * float(sd[1]),
            "nis": _finite(f.nis[i])}))
        if f.estimator != "truth":
            m = f.mean[i]
            out.append((t, "/target/estimate", {"timestamp": stamp, "frame_id": "ned", "pose": {
                "position": _v3((m[0], m[1], run.target[k, 2])),
                "orientation": quaternion(np.asarray(R_bv(0.0, 0.0, m[3]), float))}}))
            P = f.cov[i][0:2, 0:2]
            vals, vecs = np.linalg.eigh(0.5 * (P + P.T))
            yaw = math.atan2(vecs[1, 1], vecs[0, 1])   # the major axis, NED yaw
            out.append((t, "/scene/estimate", {"deletions": [], "entities": [_entity(
                t, "estimate", spheres=[{"pose": {"position": _v3((m[0], m[1],
                                                                    run.target[k, 2])),
                                                  "orientation": quaternion(np.asarray(
                                                      R_bv(0.0, 0.0, yaw), float))},
                                         "size": _v3((4 * math.sqrt(max(vals[1], 0)) + 0.5,
                                                      4 * math.sqrt(max(vals[0], 0)) + 0.5,
                                                      0.5)),
                                         "color": _rgba(0.58, 0.4, 0.74, 0.5)}])]}))
    return out


def _plan_messages(run: Run) -> list[tuple]:
    out: list[tuple] = []
    for rec, (t, path) in zip(run.replans, run.predicted, strict=False):
        t = float(t)
        out.append((t, "/plan/path", {"timestamp": _stamp(t), "frame_id": "ned", "poses": [
            {"position": _v3(p[1:4]), "orientation": _IDENTITY} for p in path]}))
        out.append((t, "/boresight/replan", {
            "t_s": t, "time_ms": float(rec["time_ms"]), "iterations": float(rec["iterations"]),
            "status": str(rec["status"]), "success": bool(rec["success"]),
            "fallback": bool(rec["fallback"]), "horizon_s": _finite(float(rec["horizon_s"]))}))
    return out


def run_messages(run: Run) -> list[tuple[float, str, Any]]:
    """Every message of the file as ``(t, channel, message)``, in time order."""
    cam = run.info.camera
    reach = view.view_reach(run.x[:, 0:3], cam)
    spacing = view.grid_spacing(reach)
    pix = view.target_pixels(run.x[:, 0:3], run.x[:, 6:9], run.target[:, 0:3], cam)
    msgs = _static(run)
    for k in sample_index(run.t, run.info.dt):
        msgs += _pose_messages(run, int(k), reach)
    msgs += _camera_messages(run, pix, spacing, reach)
    msgs += _plan_messages(run)
    msgs.sort(key=lambda m: m[0])
    return msgs


def write_mcap(run: Run, path: Path) -> Path:
    """Write ``run`` to ``path`` as MCAP (needs the ``mcap`` package: the ``mcap`` extra),
    atomically: a complete file or none."""
    from mcap.writer import CompressionType, Writer

    path = Path(path)
    with atomic_file(path) as tmp, open(tmp, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD)
        w.start(profile="", library="boresight")
        schema_ids = {name: w.register_schema(name=name, encoding="jsonschema",
                                              data=json.dumps(s).encode())
                      for name, s in SCHEMAS.items()}
        chan = {topic: w.register_channel(topic=topic, message_encoding="json",
                                          schema_id=schema_ids[name])
                for topic, name in CHANNELS.items()}
        for seq, (t, topic, msg) in enumerate(run_messages(run)):
            ns = int(round(t * 1e9))
            w.add_message(channel_id=chan[topic], log_time=ns, publish_time=ns,
                          sequence=seq, data=json.dumps(msg, separators=(",", ":"),
                                                        allow_nan=False).encode())
        w.finish()
    return path
