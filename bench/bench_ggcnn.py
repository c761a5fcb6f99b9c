"""GG-CNN benchmark: inference latency per backend and held-out Cornell accuracy -> JSON.

    python bench/bench_ggcnn.py --out bench/results/ggcnn.json [--iters 200] [--threads 2]

For each backend (plain torch, torch channels-last with fused heads, ONNX Runtime, OpenCV DNN):
forward-pass ms (median, p99) on a 300x300 input, the full ``GraspNet.predict`` ms (hole
filling, normalisation, forward, post-processing), the largest output difference to plain torch,
and the speed-up over plain torch. Accuracy: the Cornell metric on the held-out test split.
Numbers depend on the machine's load: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from h2r_bt.config import load_config  # noqa: E402
from perception.ggcnn.backends import BACKENDS, make_backend, max_difference  # noqa: E402
from perception.ggcnn.inference import GraspNet, default_weights_path, normalise  # noqa: E402


def _stats(ts):
    a = np.asarray(ts) * 1000.0
    return {"median_ms": round(float(np.median(a)), 3), "p99_ms": round(float(np.percentile(a, 99)), 3),
            "mean_ms": round(float(a.mean()), 3)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--weights", default=None, help="default: the shipped weights")
    ap.add_argument("--iters", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--threads", type=int, default=None, help="default: ggcnn.yaml inference.threads")
    ap.add_argument("--no-accuracy", action="store_true", help="skip the held-out accuracy")
    args = ap.parse_args()
    cfg = load_config("ggcnn")
    if args.threads:
        cfg["inference"]["threads"] = args.threads
    threads = int(cfg["inference"]["threads"])
    size = int(cfg["model"]["input_size"])
    weights = Path(args.weights) if args.weights else default_weights_path(cfg)
    from perception.ggcnn.train import ensure_split

    split = ensure_split(cfg, "test", quiet=True)
    depth = split.depth_m(0)
    ref_net = GraspNet.load(weights, backend="torch", cfg=cfg)
    probe = normalise(depth, float(cfg["preprocess"]["clip"]), ref_net.input_scale)[None, None]
    ref = ref_net.backend(probe)
    results = {}
    for name in BACKENDS:
        try:
            b = make_backend(name, ref_net.net, threads, size, int(cfg["inference"]["onnx_opset"]))
        except Exception as exc:  # noqa: BLE001 - report an unavailable backend, keep going
            results[name] = {"error": f"{type(exc).__name__}: {exc}"}
            continue
        for _ in range(args.warmup):
            b(probe)
        ts = []
        for _ in range(args.iters):
            t = time.perf_counter()
            b(probe)
            ts.append(time.perf_counter() - t)
        gn = GraspNet(ref_net.net, b, cfg, ref_net.meta, weights)
        tp = []
        for _ in range(max(20, args.iters // 4)):
            t = time.perf_counter()
            gn.predict(depth)
            tp.append(time.perf_counter() - t)
        diff = max_difference(ref, b(probe))
        results[name] = {"forward": _stats(ts), "predict": _stats(tp), "max_abs_diff_vs_torch": diff,
                         "matches_torch": diff <= float(cfg["inference"]["match_tolerance"])}
    base = results["torch"]["forward"]["median_ms"]
    for r in results.values():
        if "forward" in r:
            r["speedup_vs_torch"] = round(base / r["forward"]["median_ms"], 2)
    ok = {k: v for k, v in results.items() if v.get("matches_torch")}
    fastest = min(ok, key=lambda k: ok[k]["forward"]["median_ms"])
    auto = GraspNet.load(weights, backend="auto", cfg=cfg).backend_name
    report = {
        "weights": str(weights), "threads": threads, "input": f"{size}x{size}", "iters": args.iters,
        "backends": results, "fastest_matching": fastest, "auto_backend": auto,
        "goal_ms": 10.0, "goal_met": results[fastest]["forward"]["median_ms"] <= 10.0,
        "machine": {"cpu_count": os.cpu_count(), "load_avg": os.getloadavg(), "torch": torch.__version__,
                    "python": platform.python_version()},
    }
    if not args.no_accuracy:
        from perception.ggcnn.evaluate import evaluate

        report["heldout"] = evaluate(ref_net.net, split, cfg, input_scale=ref_net.input_scale)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps({k: (v["forward"]["median_ms"] if "forward" in v else v) for k, v in results.items()}))
    if "heldout" in report:
        print(f"held-out accuracy {report['heldout']['accuracy']:.1f}% ({report['heldout']['n']} images)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
