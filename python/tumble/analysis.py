"""Motion analysis: duration, distance travelled and rotation."""

from __future__ import annotations

import numpy as np

from tumble.motion import Motion


def summary(motion: Motion) -> dict:
    """Duration (s), distance travelled by the centre of mass along x (m), the root link's
    total rotation (turns, counter-clockwise positive) and the frames' contact shares."""
    com = motion.point("com")
    theta_i = motion.coord_names.index("theta")
    theta = motion.q[:, theta_i]
    rotation = float(theta[-1] - theta[0]) / (2 * np.pi) if len(theta) else 0.0
    return {
        "name": motion.name,
        "status": motion.status,
        "duration": motion.duration,
        "distance": float(com[-1, 0] - com[0, 0]) if len(com) else 0.0,
        "path_length": float(np.sum(np.abs(np.diff(com[:, 0])))) if len(com) > 1 else 0.0,
        "rotation_turns": rotation,
        "stages": len(motion.inputs),
        "contact_share": {n: float(motion.contact[:, i].mean()) for i, n in enumerate(motion.contact_names)},
    }
