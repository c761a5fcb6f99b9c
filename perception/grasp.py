"""Grasp selection (the paper's layer 2): target, imaginary plane, GG-CNN, human filter, pose.

For one frame and its layer-1 results:

1. the target: the nearest candidate attached to a person, human pixels removed
   (:mod:`perception.target`);
2. a ``crop_size`` square (300x300, native resolution) centred on the target's box;
3. the **imaginary plane**: ``plane = mean object depth + plane_offset`` (0.08 m); pixels nearer
   than ``plane - plane_depth_band`` (0.16 m) or beyond the plane are set to the plane, holes near
   the object are inpainted (cv2.inpaint), holes elsewhere become the plane — the object now looks
   like a single object on a table, as GG-CNN was trained;
4. GG-CNN maps (quality, angle, width; already Gaussian-smoothed by ``GraspNet.predict``);
5. the **human filter**: the union of both human masks dilated with a 5x5 kernel, 2 iterations
   (the paper's 5 px margin), quality zeroed there and — with ``restrict_to_target`` — outside
   the target mask, after smoothing so no blur can leak quality back;
6. the best pixel, deprojected with ``K`` at the object's measured surface depth (median of the
   object's depth around it) and moved into the base frame with that frame's ``T_base_camera``;
   width in metres = ``width_px * depth / fx``, clipped to the gripper's ``max_width``.
"""

from __future__ import annotations

from typing import Callable

import cv2
import numpy as np

from perception.imaging import deproject, dilate, to_base
from perception.target import TargetSelector
from perception.types import Grasp, GraspResult, frozen


class GraspSelector:
    """``selector(layer_input) -> GraspResult``; ``predict(depth_300) -> GraspMaps``."""

    def __init__(self, grasp_cfg: dict, target: TargetSelector, predict: Callable,
                 max_width: float, open_margin: float = 0.02, min_open: float = 0.04):
        self.target = target
        self.predict = predict
        self.size = int(grasp_cfg["crop_size"])
        self.offset = float(grasp_cfg["plane_offset"])
        self.band = float(grasp_cfg["plane_depth_band"])
        self.inpaint_radius = int(grasp_cfg["inpaint_radius"])
        self.inpaint_near = int(grasp_cfg["inpaint_near_px"])
        k = int(grasp_cfg["human_dilate_kernel"])
        self.kernel = np.ones((k, k), np.uint8)
        self.iterations = int(grasp_cfg["human_dilate_iterations"])
        self.restrict = bool(grasp_cfg["restrict_to_target"])
        self.erode = int(grasp_cfg["target_erode_px"])
        self._close = np.ones((5, 5), np.uint8)
        self.min_quality = float(grasp_cfg["min_quality"])
        self.window = int(grasp_cfg["surface_window"])
        self.max_width = float(max_width)
        self.center_chord = bool(grasp_cfg["center_on_chord"])
        self.open_margin, self.min_open = float(open_margin), float(min_open)
        j = grasp_cfg["jaw_clearance"]
        self.jaw_check = bool(j["enabled"])
        self.finger_w, self.finger_t = float(j["finger_width_m"]), float(j["finger_thickness_m"])
        self.jaw_margin = float(j["margin_m"])
        self.jaw_depth_tol = float(j["depth_tolerance_m"])
        self.jaw_cell = int(j["cell_px"])
        self.jaw_candidates = int(j["candidates"])
        # Sample grid over one finger's footprint, in units of its half-sizes.
        gu, gv = np.meshgrid(np.linspace(-1, 1, 5), np.linspace(-1, 1, 9))
        self._grid = (gu.ravel(), gv.ravel())

    def crop_window(self, bbox, shape) -> tuple[int, int]:
        """Top-left (row, col) of the crop centred on ``bbox``, kept inside the image when the
        image is large enough (otherwise centred; the outside is filled with the plane)."""
        h, w = shape
        cy, cx = (bbox[1] + bbox[3]) // 2, (bbox[0] + bbox[2]) // 2
        r0 = cy - self.size // 2
        c0 = cx - self.size // 2
        if h >= self.size:
            r0 = min(max(r0, 0), h - self.size)
        if w >= self.size:
            c0 = min(max(c0, 0), w - self.size)
        return r0, c0

    def _cut(self, image: np.ndarray, r0: int, c0: int, fill) -> np.ndarray:
        s = self.size
        h, w = image.shape[:2]
        out = np.full((s, s), fill, dtype=image.dtype)
        rs, cs = max(r0, 0), max(c0, 0)
        re, ce = min(r0 + s, h), min(c0 + s, w)
        out[rs - r0:re - r0, cs - c0:ce - c0] = image[rs:re, cs:ce]
        return out

    def imaginary_plane(self, depth_crop: np.ndarray, object_crop: np.ndarray,
                        mean_depth: float) -> np.ndarray:
        """The paper's preprocessing on a crop (float32 metres)."""
        plane = mean_depth + self.offset
        near_plane = plane - self.band
        d = depth_crop.astype(np.float32, copy=True)
        holes = ~(d > 0)  # zero, negative or NaN: no reading
        if holes.any():
            near = dilate(object_crop, self.inpaint_near) & holes
            d[holes & ~near] = plane
            if near.any():
                scale = np.float32(plane)
                filled = cv2.inpaint(np.where(near, 0, d / scale).astype(np.float32),
                                     near.view(np.uint8), self.inpaint_radius, cv2.INPAINT_NS)
                d[near] = filled[near] * scale
        d[(d > plane) | (d < near_plane)] = plane
        return d

    def __call__(self, inp) -> GraspResult:
        for name in ("detection", "body", "hand"):
            res = getattr(inp, name)
            if not res.ok:
                raise RuntimeError(f"no {name} result for frame {inp.frame.seq}: {res.error}")
        frame = inp.frame
        human = frozen(inp.body.value.mask | inp.hand.value.mask)
        target, reason = self.target(frame, inp.detection.value.candidates, human,
                                     inp.hand.value.mask)
        if target is None:
            return GraspResult(None, None, human, None, None, None, None, None, reason)
        r0, c0 = self.crop_window(target.bbox, frame.depth.shape)
        obj = self._cut(target.mask, r0, c0, False)
        depth = self.imaginary_plane(self._cut(frame.depth, r0, c0, 0.0), obj, target.mean_depth)
        maps = self.predict(depth)
        blocked = cv2.dilate(self._cut(human, r0, c0, False).view(np.uint8), self.kernel,
                             iterations=self.iterations).astype(bool)
        allowed = ~blocked
        if self.restrict:
            # Close pinholes (pixels without a reading) first, or erosion would eat the object.
            inside = cv2.morphologyEx(obj.view(np.uint8), cv2.MORPH_CLOSE, self._close)
            if self.erode:
                inside = cv2.erode(inside, np.ones((3, 3), np.uint8), iterations=self.erode)
            allowed &= inside.astype(bool)
        quality = np.where(allowed, maps.quality, 0).astype(np.float32)
        result = dict(target=target, human_mask=human, blocked=frozen(blocked),
                      crop=(r0, c0, self.size), crop_depth=frozen(depth),
                      quality=frozen(quality), angle=frozen(maps.angle))
        picked = self.pick(quality, maps, frame, human, r0, c0, target)
        if picked is None:
            return GraspResult(grasp=None, reason="no grasp away from people on the object",
                               **result)
        r, c, fingers_clear = picked
        q = float(quality[r, c])
        row, col = r0 + r, c0 + c
        angle = float(maps.angle[r, c])
        if self.center_chord:
            nr, nc = self.centre_on_chord(target.mask, row, col, angle)
            if 0 <= nr - r0 < self.size and 0 <= nc - c0 < self.size and allowed[nr - r0, nc - c0]:
                row, col = nr, nc  # still off the human margin and inside the shrunk target
        z = self.surface_depth(frame.depth, target.mask, row, col, target.mean_depth)
        fx = float(frame.K[0, 0])
        p_cam = deproject(np.array([row]), np.array([col]), np.array([z]), frame.K)[0]
        T = np.asarray(frame.T_base_camera, np.float64)
        approach = T[:3, 2].copy()
        closing = T[:3, :3] @ np.array([np.cos(angle), -np.sin(angle), 0.0])
        R = np.column_stack([closing, np.cross(approach, closing), approach])
        position = to_base(p_cam, T)
        T_grasp = np.eye(4)
        T_grasp[:3, :3], T_grasp[:3, 3] = R, position
        r, c = row - r0, col - c0
        width_px = float(maps.width_px[r, c])
        width_raw = width_px * z / fx
        grasp = Grasp(position_base=frozen(position), approach_base=frozen(approach),
                      closing_axis_base=frozen(closing), R_base_grasp=frozen(R),
                      T_base_grasp=frozen(T_grasp), angle=angle,
                      width=float(np.clip(width_raw, 0.0, self.max_width)), width_raw=width_raw,
                      width_px=width_px, quality=q, pixel=(row, col), depth=z,
                      position_camera=frozen(p_cam), fingers_clear=fingers_clear)
        return GraspResult(grasp=grasp, reason="", **result)

    def pick(self, quality, maps, frame, human, r0, c0, target):
        """(row, col, fingers_clear): the best allowed pixel (crop coordinates) whose fingers,
        opened for its width, stay clear of human pixels (``jaw_clearance``) — or, when none
        does, the best pixel with ``fingers_clear`` False; None without any candidate.

        Candidates: the best pixel of each ``cell_px`` cell, best first (so grasps elsewhere on
        the object, with other angles, get their turn). A finger's footprint — ``finger_width_m``
        across the closing axis, ``finger_thickness_m`` along it, outside the opening, grown by
        ``margin_m`` — is sampled in the image; a human pixel there that is not more than
        ``depth_tolerance_m`` behind the grasp (the fingers sweep everything in front of it) or
        has no reading blocks the candidate.
        """
        s, k = self.size, self.jaw_cell
        cells = quality[: s - s % k, : s - s % k].reshape(s // k, k, s // k, k)
        cells = cells.transpose(0, 2, 1, 3).reshape(s // k, s // k, k * k)
        best = cells.argmax(axis=2)
        score = np.take_along_axis(cells, best[..., None], axis=2)[..., 0]
        order = np.argsort(-score, axis=None, kind="stable")[: self.jaw_candidates]
        order = order[score.ravel()[order] >= self.min_quality]
        if order.size == 0:
            return None
        ci, cj = np.divmod(order, s // k)
        bi, bj = np.divmod(best.ravel()[order], k)
        rows, cols = ci * k + bi, cj * k + bj
        if not self.jaw_check:
            return int(rows[0]), int(cols[0]), True
        fx = float(frame.K[0, 0])
        z = np.full(rows.shape, target.mean_depth)
        theta = maps.angle[rows, cols].astype(np.float64)
        width = np.clip(maps.width_px[rows, cols] * z / fx, 0, self.max_width)
        open_w = np.maximum(width + self.open_margin, self.min_open)
        scale = fx / z  # px per metre at the object
        gu, gv = self._grid
        hu = self.finger_t / 2 + self.jaw_margin  # half-size along the closing axis
        hv = self.finger_w / 2 + self.jaw_margin  # half-size across it
        H, W = human.shape
        blocked = np.zeros(rows.shape, bool)
        for side in (-1.0, 1.0):
            u = side * (open_w / 2 + self.finger_t / 2)[:, None] + gu[None, :] * hu  # metres
            v = np.broadcast_to(gv[None, :] * hv, u.shape)
            cu, su = np.cos(theta)[:, None], np.sin(theta)[:, None]
            pc = (c0 + cols)[:, None] + (u * cu + v * su) * scale[:, None]
            pr = (r0 + rows)[:, None] + (-u * su + v * cu) * scale[:, None]
            pr, pc = np.rint(pr).astype(int), np.rint(pc).astype(int)
            inside = (pr >= 0) & (pr < H) & (pc >= 0) & (pc < W)
            pr, pc = np.clip(pr, 0, H - 1), np.clip(pc, 0, W - 1)
            d = frame.depth[pr, pc]
            hit = inside & human[pr, pc] & (~(d > 0) | (d < z[:, None] + self.jaw_depth_tol))
            blocked |= hit.any(axis=1)
        clear = np.flatnonzero(~blocked)
        if clear.size == 0:  # the tree's 3-D check has the last word on the best one
            return int(rows[0]), int(cols[0]), False
        return int(rows[clear[0]]), int(cols[clear[0]]), True

    def centre_on_chord(self, mask: np.ndarray, row: int, col: int, angle: float):
        """Move the grasp centre to the middle of the object's chord through it along the closing
        axis, so both fingers have the same room (GG-CNN's best pixel can sit off-centre)."""
        h, w = mask.shape
        dx, dy = np.cos(angle), -np.sin(angle)
        steps = np.arange(1, 2 * self.size)
        ends = []
        for sign in (-1.0, 1.0):
            rr = np.rint(row + sign * dy * steps).astype(int)
            cc = np.rint(col + sign * dx * steps).astype(int)
            inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
            on = np.zeros(steps.shape, bool)
            on[inside] = mask[rr[inside], cc[inside]]
            off = np.flatnonzero(~on)
            ends.append(sign * (off[0] if off.size else steps[-1]))
        mid = (ends[0] + ends[1]) / 2.0
        new_r, new_c = int(round(row + dy * mid)), int(round(col + dx * mid))
        if 0 <= new_r < h and 0 <= new_c < w and mask[new_r, new_c]:
            return new_r, new_c
        return row, col

    def surface_depth(self, depth: np.ndarray, mask: np.ndarray, row: int, col: int,
                      fallback: float) -> float:
        """Median object depth in a small window around the grasp pixel."""
        k = self.window
        r0, c0 = max(row - k, 0), max(col - k, 0)
        d = depth[r0:row + k + 1, c0:col + k + 1]
        m = mask[r0:row + k + 1, c0:col + k + 1] & (d > 0)
        return float(np.median(d[m])) if m.any() else float(fallback)
