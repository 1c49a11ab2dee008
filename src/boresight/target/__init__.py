"""Ground-target motion models (Sun & Pack, paper §VI target model).

The paper's unicycle model :func:`target_derivative` plus a family of
:class:`TargetMotion` trajectories sampled with ``state(t)`` / ``states(t)``.
"""

from boresight.target.model import target_derivative, wrap_angle
from boresight.target.motions import (
    ConstantTurn,
    RandomAgile,
    RecordedTrack,
    Sinusoid,
    StopAndGo,
    Straight,
    TargetMotion,
    TargetState,
    TargetTrack,
    TrackFileError,
)

__all__ = [
    "ConstantTurn",
    "RandomAgile",
    "RecordedTrack",
    "Sinusoid",
    "StopAndGo",
    "Straight",
    "TargetMotion",
    "TargetState",
    "TargetTrack",
    "TrackFileError",
    "target_derivative",
    "wrap_angle",
]
