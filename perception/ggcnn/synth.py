"""Synthetic GG-CNN training data: MuJoCo depth renders with geometric grasp labels.

Each sample (deterministic in ``(seed, index)``): one object of a shape family resting on (or held
above) a background plane with bumps, a possible raised slab and clutter near the crop edges, seen
from 0.2-0.7 m with a tilted, rolled camera of D435-like focal length. The depth gets D435-like
noise (z²-growing, correlated), quantisation and holes (stereo shadows at edges, dark surfaces,
speckle); then either the paper's imaginary-plane clipping (holes become the plane) or
inpainting, i.e. what the grasp worker feeds GG-CNN. Labels are grasp rectangles
``(row, col, angle, width_px)`` from the object's geometry, kept only where the grasp centre is
visible and the opening fits the gripper and GG-CNN's 150 px width range; clutter objects
get labels by the same rules wherever a grasp's whole opening is in the frame (a grasp on
them is a grasp, not a miss), even when the crop edge cuts the object.

A split is stored as one ``.npz``: ``depth`` (N,S,S) float16 relative to each image's mean,
``mean`` (N,), ``family`` (N,), ``rects`` (M,4) float32 and ``offsets`` (N+1,).
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from perception.ggcnn import shapes
from perception.ggcnn.grasp import Grasp

# 2: object orientations rendered (scene geom_sameframe fix); 3: mostly visible clutter labelled;
# 4: every clutter grasp whose whole opening (both jaw tips) is in the frame is labelled (cut-off clutter too),
#    and a banana's end segments carry grasps like its middle ones.
# 5: a dumbbell (held-out family) is long enough for its handle to show between the heads.
GENERATOR_VERSION = 5
# The random stream of a sample is seeded with SCENE_VERSION, not GENERATOR_VERSION: versions 3
# and 4 only added labels, so every seed still renders the same scene as in version 2 (old and new
# weights and labels are compared on the same images). Bump it when the scenes change. Version 5
# changed only the dumbbells' length, with the same random draws: every other image is the same.
SCENE_VERSION = 2


@dataclass
class Sample:
    family: str
    depth: np.ndarray          # float32 metres, S x S, as fed to GG-CNN (holes handled)
    clean: np.ndarray          # float32 metres, noiseless render
    object_mask: np.ndarray    # bool, pixels of the object
    grasps: list               # [Grasp] ground-truth rectangles of the object
    focal_px: float
    distance: float
    clutter_grasps: list = field(default_factory=list)   # [Grasp] on mostly visible clutter objects

    @property
    def all_grasps(self) -> list:
        """Every ground-truth rectangle of the image (what a split stores): object, then clutter."""
        return self.grasps + self.clutter_grasps


def _u(rng, lo, hi):
    """Uniform in [lo, hi]; ``lo`` when the range is empty (a size bound left no room)."""
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def _rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _quat_yaw(yaw):
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def _qmul(a, b):
    return shapes._quat_mul(a, b)


def _footprint(shape: shapes.ShapeSample) -> float:
    return max(math.hypot(p.pos[0], p.pos[1]) + max(p.size) * (2 if p.type in ("capsule", "cylinder") else 1)
               for p in shape.parts)


class Generator:
    """Renders samples with one :class:`SynthScene`; ``sample(seed, index, family)``."""

    def __init__(self, cfg: dict):
        from perception.ggcnn.scene import SynthScene

        self.cfg = cfg
        self.size = int(cfg["image_size"])
        self.scene = SynthScene(self.size)

    def sample(self, seed: int, index: int, family: str) -> Sample:
        rng = np.random.default_rng([int(seed), int(index), SCENE_VERSION])
        for _ in range(30):
            s = self._try(rng, family)
            if s is not None:
                return s
        raise RuntimeError(f"could not make a graspable {family} sample (seed {seed}, index {index})")

    # -- one attempt ----------------------------------------------------------------------------
    def _try(self, rng, family: str) -> Sample | None:
        c, S, sc = self.cfg, self.size, self.scene
        f = c["focal_px"] * (1 + _u(rng, -c["focal_jitter"], c["focal_jitter"]))
        d = _u(rng, *c["distance"])
        margin = _u(rng, *c["grasp_margin"])
        wmax = min(c["max_grasp_width"], 145.0 * d / f) - 2 * margin
        lmax = min(c["object_size"][1], d * S / f * _u(rng, 0.55, 1.0))
        if wmax < 0.008 or lmax <= c["object_size"][0]:
            return None
        L = math.exp(rng.uniform(math.log(c["object_size"][0]), math.log(lmax)))
        step = c["grasp_step_px"] * d / f
        shape = shapes.make(family, rng, L, wmax, step, int(c["round_angles"]))
        shape.dark = rng.random() < c["dark_object_probability"]
        radius = _footprint(shape)

        sc.reset()
        yaw = _u(rng, 0, 2 * math.pi)
        Rz = _rot_z(yaw)
        gap = _u(rng, *c["float_gap"]) if rng.random() < c["float_probability"] else 0.0
        t = np.array([0.0, 0.0, gap])
        obj_ids = sc.ids["obj"][: len(shape.parts)]
        for gid, p in zip(obj_ids, shape.parts):
            sc.set_geom(gid, p.type, p.size, Rz @ np.asarray(p.pos) + t, _qmul(_quat_yaw(yaw), p.quat))

        # camera: tilted, rolled, aimed near the object
        half_view = d * (S / 2) / f
        tilt = math.radians(c["camera_tilt_deg"]) * math.sqrt(rng.random())
        az = _u(rng, 0, 2 * math.pi)
        target = np.array([_u(rng, -0.25, 0.25) * half_view, _u(rng, -0.25, 0.25) * half_view, 0.0])
        view = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
        cam = target + d * view
        from perception.ggcnn.scene import look_at_quat

        quat, R_opt = look_at_quat(cam, target, _u(rng, 0, 2 * math.pi))
        sc.set_camera(cam, quat, f)

        # background: bumps, a raised slab, clutter near the crop edges
        for gid in sc.ids["bump"][: int(rng.integers(c["bumps"][0], c["bumps"][1] + 1))]:
            br = (_u(rng, 0.03, 0.15), _u(rng, 0.03, 0.15), _u(rng, *c["bump_height"]))
            ang = _u(rng, 0, 2 * math.pi)
            dist = radius + 0.5 * max(br[:2]) + _u(rng, 0.0, half_view * 1.5)
            sc.set_geom(gid, "ellipsoid", br, (dist * math.cos(ang), dist * math.sin(ang), 0.0), _quat_yaw(_u(rng, 0, 6.3)))
        if rng.random() < 0.25:
            ang = _u(rng, 0, 2 * math.pi)
            hx, hy, hz = 0.5, 0.5, _u(rng, 0.01, 0.08)
            edge = radius + _u(rng, 0.01, half_view)
            ctr = np.array([(edge + hx) * math.cos(ang), (edge + hx) * math.sin(ang), 0.0])
            tilt_q = (math.cos(0.5 * _u(rng, -0.3, 0.3)), 0.0, math.sin(0.5 * _u(rng, -0.3, 0.3)), 0.0)
            sc.set_geom(sc.ids["slab"][0], "box", (hx, hy, hz), ctr, _qmul(_quat_yaw(ang), tilt_q))
        clutter = []  # (geom id, primitive with grasps, yaw rotation, centre)
        for gid in sc.ids["clut"][: int(rng.integers(c["clutter"][0], c["clutter"][1] + 1))]:
            typ = str(rng.choice(["box", "sphere", "capsule", "cylinder", "ellipsoid"]))
            sz = (_u(rng, 0.01, 0.05), _u(rng, 0.01, 0.05), _u(rng, 0.01, 0.04))
            ang = _u(rng, 0, 2 * math.pi)
            dist = max(_u(rng, 110, 200) * d / f, radius + max(sz) * 2 + 0.01)
            z = sz[2] if typ in ("box", "ellipsoid") else sz[0]
            rq = (1.0, 0.0, 0.0, 0.0) if rng.random() < 0.5 else shapes._quat_y90()
            cyaw = _u(rng, 0, 6.3)
            ctr = np.array([target[0] + dist * math.cos(ang), target[1] + dist * math.sin(ang), z])
            sc.set_geom(gid, typ, sz, ctr, _qmul(_quat_yaw(cyaw), rq))
            clutter.append((gid, shapes.primitive(typ, sz, rq, step, int(c["round_angles"])), _rot_z(cyaw), ctr))

        clean, seg = sc.render()
        obj_geoms = np.array(obj_ids)
        mask = np.isin(seg, obj_geoms)
        if mask.sum() < 20:
            return None
        grasps = self._labels(shape, Rz, t, cam, R_opt, f, margin, clean, mask)
        if not grasps:
            return None
        on_clutter = []
        if c["clutter_labels"]:
            for gid, prim, Rc, ctr in clutter:
                on_clutter += self._clutter_labels(prim, Rc, ctr, cam, R_opt, f, margin, clean, seg == gid)
        depth = self._sensor(rng, clean, mask, shape.dark, seg)
        return Sample(family, depth, clean, mask, grasps, f, d, on_clutter)

    def _clutter_labels(self, prim, Rc, ctr, cam, R_opt, f, margin, clean, cmask):
        """Labels of one clutter object: its grasps that are whole in the frame.

        A clutter object cut by the crop edge is still an object: a grasp closing across a visible
        part of it is a real grasp. So each of its geometric grasps gets the main object's rules
        (:meth:`_labels`: centre visible on it, opening fits the gripper) and is kept when its
        whole opening (both jaw tips, i.e. the object's chord plus both margins) lies at least
        ``clutter_border_px`` inside the frame: a grasp reaching out of the image is not one the
        camera can confirm. ``clutter_min_visible`` (default 0) can still demand that
        a share of its grasp centres be in view before any is labelled (0.6 was generator v3).
        """
        if cmask.sum() < 20 or not prim.points:
            return []
        S = self.size
        need = float(self.cfg["clutter_min_visible"])
        if need > 0:
            seen = 0
            for p in prim.points:
                rc, z = self._project(Rc @ p + ctr, cam, R_opt, f)
                ri, ci = int(round(rc[0])), int(round(rc[1]))
                if 0 <= ri < S and 0 <= ci < S and cmask[ri, ci] and abs(clean[ri, ci] - z) <= 0.01:
                    seen += 1
            if seen < need * len(prim.points):
                return []
        b, out = float(self.cfg["clutter_border_px"]), []
        for g in self._labels(prim, Rc, ctr, cam, R_opt, f, margin, clean, cmask):
            dr, dc = -math.sin(g.angle) * g.width_px / 2, math.cos(g.angle) * g.width_px / 2
            if all(b <= g.row + k * dr <= S - 1 - b and b <= g.col + k * dc <= S - 1 - b for k in (-1, 1)):
                out.append(g)
        return out

    def _project(self, pw, cam, R_opt, f):
        pc = R_opt.T @ (pw - cam)
        S = self.size
        return np.array([f * pc[1] / pc[2] + S / 2 - 0.5, f * pc[0] / pc[2] + S / 2 - 0.5]), pc[2]

    def _labels(self, shape, Rz, t, cam, R_opt, f, margin, clean, mask):
        """Grasp rectangles of ``shape`` posed by ``Rz``, ``t``: centre visible on ``mask`` at the
        computed depth, opening (width + 2 margins) within the 7 cm gripper and 3-150 px."""
        S, out = self.size, []
        gmax = 0.07
        for p, cl, w in zip(shape.points, shape.closings, shape.widths):
            opening = w + 2 * margin
            if opening > gmax:
                continue
            pw = Rz @ p + t
            cw = Rz @ cl
            (rc, z) = self._project(pw, cam, R_opt, f)
            e1, _ = self._project(pw + cw * opening / 2, cam, R_opt, f)
            e0, _ = self._project(pw - cw * opening / 2, cam, R_opt, f)
            r, c = rc
            if not (2 <= r < S - 2 and 2 <= c < S - 2):
                continue
            ri, ci = int(round(r)), int(round(c))
            if not mask[ri, ci] or abs(clean[ri, ci] - z) > 0.01:
                continue
            dr, dc = e1 - e0
            width_px = math.hypot(dr, dc)
            if width_px > 150.0 or width_px < 3.0:
                continue
            out.append(Grasp(float(r), float(c), math.atan2(-dr, dc), width_px))
        return out

    def _sensor(self, rng, clean, mask, dark, seg):
        """D435-like noise, quantisation and holes; then imaginary plane or inpainting."""
        c, S = self.cfg, self.size
        z = clean.astype(np.float64)
        sigma = c["noise_sigma_base"] + c["noise_sigma_quad"] * z ** 2
        depth = z + rng.standard_normal(z.shape) * sigma
        g = max(2, S // 30)
        low = cv2.resize(rng.standard_normal((g, g)).astype(np.float32), (S, S), interpolation=cv2.INTER_CUBIC)
        depth += low * c["noise_lowfreq"] * _u(rng, 0.2, 1.0) * (z / 0.5)
        q = c["quantisation"]
        depth = np.round(depth / q) * q
        holes = np.zeros(z.shape, bool)
        if rng.random() < c["edge_hole_probability"]:
            grad = np.maximum(np.abs(np.diff(z, axis=0, prepend=z[:1])), np.abs(np.diff(z, axis=1, prepend=z[:, :1])))
            edges = (grad > 0.008).astype(np.uint8)
            w = int(rng.integers(c["edge_hole_width"][0], c["edge_hole_width"][1] + 1))
            ang = _u(rng, 0, 2 * math.pi)
            k = np.zeros((2 * w + 1, 2 * w + 1), np.uint8)
            for i in range(w + 1):  # one-sided smear: the stereo shadow
                k[w + int(round(i * math.sin(ang))), w + int(round(i * math.cos(ang)))] = 1
            shadow = cv2.dilate(edges, k).astype(bool)
            ragged = rng.random(z.shape) < _u(rng, 0.5, 0.95)
            holes |= shadow & ragged
        if dark:
            blob = cv2.GaussianBlur(rng.random(z.shape).astype(np.float32), (0, 0), 3)
            frac = _u(rng, *c["dark_hole_fraction"])
            thr = np.quantile(blob[mask], 1 - frac) if mask.any() else 1.0
            holes |= mask & (blob >= thr)
        holes |= rng.random(z.shape) < _u(rng, *c["speckle_fraction"])
        depth = np.where(holes, 0.0, depth).astype(np.float32)
        if rng.random() < c["imaginary_plane_probability"]:
            valid = mask & (depth > 0)
            d_obj = float(depth[valid].mean()) if valid.any() else float(clean[mask].mean())
            bg = d_obj + 0.08
            fg = bg - 0.16
            return np.where((depth > bg) | (depth < fg), bg, depth).astype(np.float32)
        from perception.ggcnn.inference import fill_holes

        return fill_holes(depth)

    def close(self):
        self.scene.close()


# -- splits ---------------------------------------------------------------------------------------
_WORKER: Generator | None = None


def _init(cfg):
    global _WORKER
    _WORKER = Generator(cfg)


def _job(args):
    seed, index, family = args
    s = _WORKER.sample(seed, index, family)
    rects = np.array([[g.row, g.col, g.angle, g.width_px] for g in s.all_grasps], np.float32)
    m = float(s.depth.mean())
    return index, (s.depth - m).astype(np.float16), m, s.family, rects


# data config keys that choose splits (each split's seed, count and families are key parts of
# their own) or how many processes render them: not part of what an image looks like
SPLIT_CHOICE_KEYS = ("extra_train_families", "train_families", "test_only_families", "train_seed",
                     "train_count", "test_seed", "test_count", "workers")


def split_key(cfg: dict, seed: int, count: int, families) -> str:
    """Cache key of a split: generator config, seed, count, its families and the generator version.

    Keys that only choose splits (``SPLIT_CHOICE_KEYS``) are left out, so a bigger training split
    does not re-render the validation and held-out splits."""
    cfg = {k: v for k, v in cfg.items() if k not in SPLIT_CHOICE_KEYS}
    blob = json.dumps({"cfg": cfg, "seed": seed, "count": count, "families": list(families),
                       "v": GENERATOR_VERSION}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:10]


def family_of(index: int, families) -> str:
    """Families are cycled so every split is balanced."""
    return families[index % len(families)]


def generate(cfg: dict, seed: int, count: int, families, path: Path, workers: int = 2, progress=None) -> Path:
    """Render ``count`` samples with ``seed`` into ``path`` (.npz) using ``workers`` processes."""
    families = list(families)
    jobs = [(seed, i, family_of(i, families)) for i in range(count)]
    S = int(cfg["image_size"])
    depth = np.zeros((count, S, S), np.float16)
    mean = np.zeros(count, np.float32)
    fam = np.zeros(count, np.int16)
    rects: list = [None] * count
    if workers <= 1:
        _init(cfg)
        results = map(_job, jobs)
        pool = None
    else:
        ctx = mp.get_context("spawn")
        pool = ctx.Pool(workers, initializer=_init, initargs=(cfg,))
        results = pool.imap_unordered(_job, jobs, chunksize=8)
    try:
        for i, dep, m, family, r in results:
            depth[i], mean[i], fam[i], rects[i] = dep, m, families.index(family), r
            if progress is not None:
                progress.update(1)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    offsets = np.zeros(count + 1, np.int64)
    offsets[1:] = np.cumsum([len(r) for r in rects])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, depth=depth, mean=mean, family=fam, rects=np.concatenate(rects).astype(np.float32),
             offsets=offsets, families=np.array(families), seed=np.array(seed))
    tmp.replace(path)
    return path


@dataclass
class Split:
    depth: np.ndarray      # (N,S,S) float16, relative to mean
    mean: np.ndarray
    family: np.ndarray
    rects: np.ndarray
    offsets: np.ndarray
    families: list

    def __len__(self):
        return len(self.mean)

    def grasps(self, i: int) -> list[Grasp]:
        r = self.rects[self.offsets[i]: self.offsets[i + 1]]
        return [Grasp(float(a), float(b), float(c), float(w)) for a, b, c, w in r]

    def depth_m(self, i: int) -> np.ndarray:
        return self.depth[i].astype(np.float32) + self.mean[i]

    def family_name(self, i: int) -> str:
        return self.families[int(self.family[i])]


def load_split(path: Path) -> Split:
    z = np.load(path)
    return Split(z["depth"], z["mean"], z["family"], z["rects"], z["offsets"], [str(f) for f in z["families"]])
