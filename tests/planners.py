"""A planner wrapper for tests: it keeps what the closed loop handed the planner it wraps."""

from __future__ import annotations

import numpy as np


class RecordingPlanner:
    """Wraps a planner; ``seen`` holds ``(t, target, estimate)`` of every call and ``states``
    ``(t, own_state, wind)`` (copies)."""

    def __init__(self, inner):
        self.inner, self.name, self.seen, self.states = inner, inner.name, [], []

    def reset(self):
        self.seen.clear()
        self.states.clear()
        self.inner.reset()

    def plan(self, t, own_state, target, estimate=None, wind=None):
        self.seen.append((t, target, estimate))
        self.states.append((t, np.array(own_state), None if wind is None else np.array(wind)))
        return self.inner.plan(t, own_state, target, estimate, wind)
