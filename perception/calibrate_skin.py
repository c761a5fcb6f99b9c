"""Measure the skin model's statistics (perception.yaml ``segmentation.hand.skin``) from frames.

    python -m perception.calibrate_skin                      # the simulated person (default set)
    python -m perception.calibrate_skin --scenario palm --seeds 0 1 2

The pixels that matter for safety are the person's pixels near the handed-over object (fingers,
thumb, palm): for every frame, the truth HUMAN pixels within ``near_m`` (3-D) of the truth object
(:func:`perception.evaluate.near_object`) with enough light to have a colour (max channel at
least ``--min-value``). Their log-chromaticity (log R/G, log B/G) gets a *robust* mean and sigma
(median and 1.4826 x MAD per axis — a sleeve or a rim blended with the object is an outlier, not
skin) and the correlation of the pixels within 3 robust sigmas. Prints the YAML to paste (or
compare); deterministic for given scenarios and seeds.

For a real partner the same recipe applies to a labelled capture: take the hand pixels, compute
``perception.segmentation.log_chroma`` of them and put the robust statistics into
``segmentation.hand.skin``.
"""

from __future__ import annotations

import argparse
import json
import os
import warnings

import numpy as np

DEFAULT_SCENARIOS = ("static-pinch", "side-grasp", "palm", "two-hands", "side-left", "side-right",
                     "tremor", "wide-object")


def skin_pixels(frame, near_m: float, min_value: int) -> np.ndarray:
    """(N, 2) log-chromaticity of the truth human pixels near the object in one frame."""
    from perception.evaluate import near_object
    from perception.segmentation import log_chroma

    near = near_object(frame, near_m) & (frame.rgb.max(axis=2) >= min_value)
    lrg, lbg = log_chroma(frame.rgb)
    return np.stack([lrg[near], lbg[near]], axis=1)


def robust_stats(x: np.ndarray) -> dict:
    """Median / 1.4826 MAD per axis, correlation of the inliers (within 3 robust sigmas)."""
    med = np.median(x, axis=0)
    sig = 1.4826 * np.median(np.abs(x - med), axis=0)
    inl = np.all(np.abs(x - med) <= 3 * sig, axis=1)
    rho = float(np.corrcoef(x[inl].T)[0, 1])
    return {"log_rg_mean": round(float(med[0]), 4), "log_bg_mean": round(float(med[1]), 4),
            "log_rg_sigma": round(float(sig[0]), 4), "log_bg_sigma": round(float(sig[1]), 4),
            "corr": round(rho, 3), "pixels": int(x.shape[0]), "inliers": round(float(inl.mean()), 4)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", action="append", default=None,
                    help=f"scenario (repeatable; default {', '.join(DEFAULT_SCENARIOS)})")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--frames", type=int, default=3, help="frames per scenario and seed")
    ap.add_argument("--near-m", type=float, default=0.05)
    ap.add_argument("--min-value", type=int, default=40)
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from sim.world import HandoverWorld

    xs = []
    for name in args.scenario or DEFAULT_SCENARIOS:
        for seed in args.seeds:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                world = HandoverWorld(name, seed, overrides=["human.arrive.duration=0.1"])
            try:
                world.advance(0.3)
                for _ in range(args.frames):
                    xs.append(skin_pixels(world.camera.latest(), args.near_m, args.min_value))
                    world.advance(0.2)
            finally:
                world.close()
    stats = robust_stats(np.concatenate(xs))
    print(json.dumps(stats, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
