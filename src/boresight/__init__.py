"""boresight: flight planning for a fixed-wing UAV with a non-gimbaled camera."""

__version__ = "0.1.0"
