"""Small, vectorised image helpers shared by the perception modules (numpy + OpenCV).

Depth images are float32 metres with 0 for "no reading"; masks are bool. Pixel (row, col) maps
to the camera optical frame (x right, y down, z forward) with the 3x3 intrinsics ``K``.
"""

from __future__ import annotations

import cv2
import numpy as np


def depth_edges(depth: np.ndarray, jump_abs: float, jump_rel: float) -> np.ndarray:
    """Pixels where depth jumps to a 4-neighbour by more than ``jump_abs + jump_rel * depth``
    (either side of the jump is marked). Pixels without a reading (0 or NaN) are edges too, but
    do not mark their neighbours: scattered holes must not shatter a surface into pieces."""
    d = np.nan_to_num(depth, nan=0.0)
    valid = d > 0
    thr = jump_abs + jump_rel * d
    edge = ~valid
    both = valid[:, 1:] & valid[:, :-1]
    dx = both & (np.abs(d[:, 1:] - d[:, :-1]) > np.minimum(thr[:, 1:], thr[:, :-1]))
    both = valid[1:, :] & valid[:-1, :]
    dy = both & (np.abs(d[1:, :] - d[:-1, :]) > np.minimum(thr[1:, :], thr[:-1, :]))
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    return edge


def colour_edges(rgb: np.ndarray, threshold: float) -> np.ndarray:
    """Pixels where any channel of YCrCb changes by more than ``threshold`` (0..255) to a
    4-neighbour: boundaries between differently coloured surfaces (e.g. a finger on a can)."""
    ycc = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YCrCb).astype(np.int16)
    gx = np.abs(ycc[:, 1:] - ycc[:, :-1]).max(axis=2) > threshold
    gy = np.abs(ycc[1:, :] - ycc[:-1, :]).max(axis=2) > threshold
    edge = np.zeros(rgb.shape[:2], bool)
    edge[:, 1:] |= gx
    edge[:, :-1] |= gx
    edge[1:, :] |= gy
    edge[:-1, :] |= gy
    return edge


def downsample(image: np.ndarray, step: int) -> np.ndarray:
    """Every ``step``-th pixel (no averaging, so depth never mixes across edges)."""
    return image if step == 1 else image[::step, ::step]


def upsample_mask(mask: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Nearest-neighbour resize of a bool mask to ``shape`` (rows, cols)."""
    if mask.shape == tuple(shape):
        return mask
    return cv2.resize(mask.view(np.uint8), (shape[1], shape[0]),
                      interpolation=cv2.INTER_NEAREST).astype(bool)


def upsample_mask_labels(labels: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Nearest-neighbour resize of a uint8 label image to ``shape`` (rows, cols)."""
    if labels.shape == tuple(shape):
        return labels.copy()
    return cv2.resize(labels, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)


def dilate(mask: np.ndarray, radius_px: int) -> np.ndarray:
    """Grow a bool mask by a disc of ``radius_px`` pixels (0: unchanged). Large radii use a
    distance transform (linear time) instead of a huge structuring element."""
    if radius_px <= 0:
        return mask
    # Only the mask's bounding box grown by the radius can change: work there (a hand or an
    # object covers a small part of the image; the result is identical).
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return mask
    cols = np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    r0, r1 = max(rows[0] - radius_px, 0), min(rows[-1] + radius_px + 1, h)
    c0, c1 = max(cols[0] - radius_px, 0), min(cols[-1] + radius_px + 1, w)
    sub = np.ascontiguousarray(mask[r0:r1, c0:c1])
    if radius_px > 6:
        dist = cv2.distanceTransform((~sub).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        grown = dist <= radius_px
    else:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_px + 1, 2 * radius_px + 1))
        grown = cv2.dilate(sub.view(np.uint8), k).astype(bool)
    out = np.zeros((h, w), bool)
    out[r0:r1, c0:c1] = grown
    return out


def metres_to_px(metres: float, depth: float, fx: float) -> int:
    """How many pixels ``metres`` spans at ``depth`` (rounded up; depth floored at 5 cm)."""
    return int(np.ceil(metres * fx / max(depth, 0.05)))


def deproject(rows: np.ndarray, cols: np.ndarray, z: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Pixels with depth ``z`` -> Nx3 points in the camera optical frame."""
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    x = (np.asarray(cols, np.float64) - cx) * z / fx
    y = (np.asarray(rows, np.float64) - cy) * z / fy
    return np.stack([x, y, np.asarray(z, np.float64)], axis=-1)


def to_base(points_camera: np.ndarray, T_base_camera: np.ndarray) -> np.ndarray:
    """Nx3 (or 3,) camera-frame points -> base frame."""
    T = np.asarray(T_base_camera, np.float64)
    return points_camera @ T[:3, :3].T + T[:3, 3]


def to_camera(points_base: np.ndarray, T_base_camera: np.ndarray) -> np.ndarray:
    """Nx3 (or 3,) base-frame points -> camera optical frame (the inverse of :func:`to_base`)."""
    T = np.asarray(T_base_camera, np.float64)
    return (np.asarray(points_base, np.float64) - T[:3, 3]) @ T[:3, :3]


def project(points_camera: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nx3 camera-frame points (z > 0) -> (rows, cols) as floats (the inverse of
    :func:`deproject`)."""
    p = np.asarray(points_camera, np.float64).reshape(-1, 3)
    cols = K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]
    rows = K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]
    return rows, cols


def bbox_of(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) of a bool mask, x1/y1 exclusive; None when empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def largest_component(mask: np.ndarray) -> np.ndarray:
    """The largest 8-connected part of a bool mask (empty stays empty)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
    if n <= 2:
        return mask
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return labels == best
