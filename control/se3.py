"""Small SE(3) helpers on 4x4 matrices: pose errors, axis-angle, building rotations.

Errors are expressed in base-frame axes so that a base-frame twist ``[v; w]`` that is
proportional to them moves the current pose toward the target:
``e_pos = p_target - p``, ``e_rot = log(R_target R^T)`` (rotation vector, |e_rot| <= pi).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def pose_error(T: np.ndarray, T_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position error (3,), rotation-vector error (3,)), both in base axes."""
    e_pos = T_target[:3, 3] - T[:3, 3]
    e_rot = pin.log3(T_target[:3, :3] @ T[:3, :3].T)
    return e_pos, np.asarray(e_rot)


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (rad, in [0, pi]) of the rotation taking R_a to R_b."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def exp_rotation(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w``."""
    return np.asarray(pin.exp3(np.asarray(w, dtype=float)))


def integrate_pose(T: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Move pose ``T`` by the base-frame twist (v, w) of its origin for ``dt`` seconds."""
    out = T.copy()
    out[:3, 3] = T[:3, 3] + v * dt
    out[:3, :3] = exp_rotation(w * dt) @ T[:3, :3]
    return out


def unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError("cannot normalise a zero vector")
    return np.asarray(v, dtype=float) / n


def make_pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T
