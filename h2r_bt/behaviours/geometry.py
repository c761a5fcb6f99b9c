"""Small camera geometry helpers for the monitors (pinhole model, base <-> camera frames)."""

from __future__ import annotations

from typing import Optional

import numpy as np


def to_camera(T_base_camera: np.ndarray, p_base: np.ndarray) -> np.ndarray:
    """A base-frame point in the camera's optical frame."""
    R, t = T_base_camera[:3, :3], T_base_camera[:3, 3]
    return R.T @ (np.asarray(p_base, dtype=float) - t)


def project(K: np.ndarray, p_cam: np.ndarray) -> Optional[tuple[float, float]]:
    """Pixel (u = column, v = row) of a camera-frame point, None behind the camera."""
    if p_cam[2] <= 1e-6:
        return None
    return (K[0, 0] * p_cam[0] / p_cam[2] + K[0, 2], K[1, 1] * p_cam[1] / p_cam[2] + K[1, 2])


def patch_depth(depth: np.ndarray, uv: tuple[float, float], half: int) -> Optional[float]:
    """Median valid depth (> 0) in a (2 half + 1)^2 patch around a pixel, None if none."""
    h, w = depth.shape
    u, v = int(round(uv[0])), int(round(uv[1]))
    if not (0 <= u < w and 0 <= v < h):
        return None
    patch = depth[max(0, v - half):v + half + 1, max(0, u - half):u + half + 1]
    valid = patch[patch > 0]
    return float(np.median(valid)) if valid.size else None


def deproject(K: np.ndarray, rows: np.ndarray, cols: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(N, 3) camera-frame points of pixels at depths z."""
    x = (cols - K[0, 2]) * z / K[0, 0]
    y = (rows - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=1)
