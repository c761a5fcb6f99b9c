"""GG-CNN benchmark: inference latency per backend, each in its own process, and held-out accuracy.

    python bench/bench_ggcnn.py --out bench/results/ggcnn.json [--iters 200] [--threads 2]

Every backend (``perception.ggcnn.backends.BACKENDS``) is loaded and timed in a fresh Python
process (``--worker NAME``), one after the other, so no backend's thread pool (ONNX Runtime's
spinning workers, torch's OpenMP team, OpenCV's pool) can slow another: in one process they did
(torch 364 ms in the old bench, 37 ms alone). Per backend: forward-only ms (the backend call on a
prepared float32 [V,1,N,N] input: the frame's V test-time views, ``inference.views``; N = 300 /
downsample padded to a multiple of 12, 156 for our weights) and full ``GraspNet.predict`` ms on a clean frame and on
one with D435-like holes (inpainting), each as median / p99 / mean; the largest raw-output
difference to plain torch; the speed-up over plain torch. The load average is recorded before
and after each worker: on a shared machine, quote medians with the load. Accuracy: the Cornell
metric on the held-out test split, computed in the parent after all timings.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from h2r_bt.config import load_config  # noqa: E402


def _stats(ts):
    a = np.asarray(ts) * 1000.0
    return {"median_ms": round(float(np.median(a)), 3), "p99_ms": round(float(np.percentile(a, 99)), 3),
            "mean_ms": round(float(a.mean()), 3), "n": len(a)}


def _timed(f, iters: int, warmup: int):
    for _ in range(warmup):
        f()
    ts = []
    for _ in range(iters):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return _stats(ts)


def bench_frames(cfg: dict):
    """(clean depth, depth with holes), float32 metres, from the first held-out test image."""
    from perception.ggcnn.train import ensure_split

    split = ensure_split(cfg, "test", quiet=True)
    clean = split.depth_m(0)
    rng = np.random.default_rng(0)
    holes = clean.copy()
    holes[rng.random(clean.shape) < 0.01] = 0.0            # speckle
    holes[100:140, 180:184] = 0.0                          # a stereo-shadow band
    holes[200:230, 60:90][rng.random((30, 30)) < 0.5] = np.nan  # a dark patch
    return clean, holes


def worker(args) -> int:
    """Time one backend in this process and print one JSON line; raw outputs go to --raw-out."""
    cfg = load_config("ggcnn")
    if args.threads:
        cfg["inference"]["threads"] = args.threads
    cfg["inference"]["views"] = args.views.split(",")
    from perception.ggcnn.inference import GraspNet

    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    net = GraspNet.load(args.weights, backend=args.worker, cfg=cfg)
    load_s = time.perf_counter() - t
    clean, holes = bench_frames(cfg)
    x = net.network_input(clean)  # [V,1,N,N]: one frame's test-time views (inference.views)
    out = {
        "backend": net.backend_name,
        "network_input": list(x.shape),
        "load_s": round(load_s, 2),
        "forward": _timed(lambda: net.backend(x), args.iters, args.warmup),
        "predict": _timed(lambda: net.predict(clean), args.iters, args.warmup),
        "predict_holes": _timed(lambda: net.predict(holes), max(10, args.iters // 4), 3),
        "loadavg_before_after": [round(load0, 2), round(os.getloadavg()[0], 2)],
    }
    np.save(args.raw_out, np.stack(net.backend(x)))
    print(json.dumps(out))
    return 0


def heldout_accuracy(cfg: dict, weights: str, threads: int) -> dict:
    """Cornell accuracy of ``weights`` on the held-out test split (overall and per family)."""
    import torch

    from perception.ggcnn.evaluate import evaluate
    from perception.ggcnn.train import ensure_split
    from perception.ggcnn.weights import load_network

    torch.set_num_threads(threads)
    net, meta = load_network(weights)
    result = evaluate(net, ensure_split(cfg, "test", quiet=True), cfg,
                      input_scale=float(meta.get("input_scale", 1.0)), downsample=int(meta.get("downsample", 1)))
    print(f"held-out accuracy {result['accuracy']:.1f}% ({result['n']} images)", file=sys.stderr)
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="JSON report to write")
    ap.add_argument("--weights", default=None, help="default: the shipped weights")
    ap.add_argument("--iters", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--threads", type=int, default=None, help="default: ggcnn.yaml inference.threads")
    ap.add_argument("--backends", default=None, help="comma-separated subset (default: all)")
    ap.add_argument("--views", default=None, help="comma-separated test-time views (default: ggcnn.yaml "
                    "inference.views; identity: GG-CNN's single pass)")
    ap.add_argument("--no-accuracy", action="store_true", help="skip the held-out accuracy")
    ap.add_argument("--accuracy-only", action="store_true",
                    help="re-score only the held-out accuracy into an existing --out report, keeping its "
                         "timings (new weights of the same architecture: the speed is the network's)")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--raw-out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    cfg = load_config("ggcnn")
    from perception.ggcnn.backends import BACKENDS
    from perception.ggcnn.inference import default_weights_path
    from perception.ggcnn.views import check_views

    args.views = ",".join(check_views(args.views.split(",") if args.views else cfg["inference"]["views"]))
    cfg["inference"]["views"] = args.views.split(",")

    args.weights = str(Path(args.weights) if args.weights else default_weights_path(cfg))
    if args.worker:
        return worker(args)
    if not args.out:
        ap.error("--out is required")
    if args.accuracy_only:
        report = json.loads(Path(args.out).read_text())
        report["heldout"] = heldout_accuracy(cfg, args.weights, int(args.threads or cfg["inference"]["threads"]))
        report["heldout_weights"] = args.weights
        report["heldout_command"] = "python " + " ".join(sys.argv)
        report["heldout_date_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
        return 0
    names = args.backends.split(",") if args.backends else list(BACKENDS)
    unknown = [n for n in names if n not in BACKENDS]
    if unknown:
        ap.error(f"unknown backend(s) {unknown} (known: {', '.join(BACKENDS)})")
    if "torch" not in names:
        names.insert(0, "torch")  # the reference for the output difference
    threads = int(args.threads or cfg["inference"]["threads"])
    bench_frames(cfg)  # render/cache the split before any timing
    results, raws = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            raw = Path(tmp) / f"{name}.npy"
            cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", name, "--raw-out", str(raw),
                   "--weights", args.weights, "--iters", str(args.iters), "--warmup", str(args.warmup),
                   "--threads", str(threads), "--views", args.views]
            p = subprocess.run(cmd, capture_output=True, text=True)
            lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
            if p.returncode != 0 or not lines:
                err = (p.stderr.strip().splitlines() or ["no output"])[-1]
                results[name] = {"error": err}
                print(f"{name}: failed: {err}", file=sys.stderr)
                continue
            results[name] = json.loads(lines[-1])
            raws[name] = np.load(raw)
            r = results[name]
            print(f"{name:15s} forward {r['forward']['median_ms']:8.2f} ms (p99 {r['forward']['p99_ms']:.2f})  "
                  f"predict {r['predict']['median_ms']:8.2f} ms  with holes {r['predict_holes']['median_ms']:8.2f} ms  "
                  f"load {r['loadavg_before_after']}", file=sys.stderr)
    tol = float(cfg["inference"]["match_tolerance"])
    base = results.get("torch", {}).get("forward", {}).get("median_ms")
    for name, r in results.items():
        if name in raws and "torch" in raws:
            r["max_abs_diff_vs_torch"] = float(np.max(np.abs(raws[name] - raws["torch"])))
            r["matches_torch"] = r["max_abs_diff_vs_torch"] <= tol
            if base:
                r["speedup_vs_torch"] = round(base / r["forward"]["median_ms"], 2)
    ok = {k: v for k, v in results.items() if v.get("matches_torch")}
    fastest = min(ok, key=lambda k: ok[k]["forward"]["median_ms"]) if ok else None
    fastest_predict = min(ok, key=lambda k: ok[k]["predict"]["median_ms"]) if ok else None
    report = {
        "command": "python " + " ".join(sys.argv),
        "weights": args.weights, "threads": threads, "input": "300x300", "iters": args.iters,
        "views": list(cfg["inference"]["views"]),
        "isolation": "one fresh process per backend, run one after another",
        "backends": results, "fastest_matching_forward": fastest, "fastest_matching_predict": fastest_predict,
        "goal_ms": 10.0,
        "goal_met_forward": bool(fastest and results[fastest]["forward"]["median_ms"] <= 10.0),
        "goal_met_predict": bool(fastest_predict and results[fastest_predict]["predict"]["median_ms"] <= 10.0),
        "machine": {"cpu_count": os.cpu_count(), "loadavg_end": [round(v, 2) for v in os.getloadavg()],
                    "cpu": platform.processor() or platform.machine(), "python": platform.python_version(),
                    "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
    }
    if not args.no_accuracy:
        report["heldout"] = heldout_accuracy(cfg, args.weights, threads)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
