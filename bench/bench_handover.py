"""Handover benchmark: initiation time, time to handover per scenario, a per-object sweep.

    python bench/bench_handover.py --out bench/results/handover.json            # the default set
    python bench/bench_handover.py --seeds 3 --scenarios static-pinch palm --objects all

Every run is a full simulated handover (`h2r_bt.runner.Session`, lockstep perception unless
``--concurrent``). Reported:

- ``initiation``: handover initiation time (object presented and held still -> first arm
  command) over all successful-or-not runs that moved; the paper's minimum was 0.196 s, our
  5-frame window at 30 fps allows 0.167 s (``goal_s``).
- ``scenarios``: per tree and scenario, the outcomes and the median / p99 time to handover
  (object presented -> object held and pulled free) over the seeds, plus contacts and clearance.
- ``objects``: per tree, the 13 YCB food objects of the paper's Table I presented like
  ``static-pinch`` (``--set object=NAME``), with the paper's outcome categories in percent
  (success, safety stop, grasp fail, detection fail) -- a simulated counterpart of Table I.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from h2r_bt.config import REPO_ROOT  # noqa: E402
from h2r_bt.runner import Session  # noqa: E402

TREES = {"open": "trees/handover.yaml", "closed": "trees/handover_closed_loop.yaml"}
OBJECTS = ["spam", "banana", "lemon", "strawberry", "peach", "pear", "plum", "mustard", "tuna",
           "sugar", "biscuits", "custard", "jelly"]  # the paper's Table I order
OUTCOMES = ["success", "safety_stop", "grasp_fail", "detection_fail", "error"]
PAPER_TABLE_I = {  # success / safety stop / grasp fail / detection fail, % of 40 trials
    "spam": [92.5, 7.5, 0, 0], "banana": [80, 10, 10, 0], "lemon": [80, 7.5, 12.5, 0],
    "strawberry": [75, 10, 12.5, 2.5], "peach": [85, 2.5, 12.5, 0], "pear": [92.5, 5, 2.5, 0],
    "plum": [85, 10, 5, 0], "mustard": [80, 5, 15, 0], "tuna": [82.5, 0, 17.5, 0],
    "sugar": [80, 0, 15, 5], "biscuits": [75, 0, 25, 0], "custard": [82.5, 7.5, 7.5, 2.5],
    "jelly": [75, 10, 5, 10],
}


def stats(values: list) -> dict:
    v = [x for x in values if x is not None]
    if not v:
        return {"n": 0, "median": None, "p99": None, "min": None, "max": None}
    a = np.asarray(v, dtype=float)
    return {"n": len(v), "median": round(float(np.median(a)), 4),
            "p99": round(float(np.percentile(a, 99)), 4), "min": round(float(a.min()), 4),
            "max": round(float(a.max()), 4)}


def one_run(tree: str, scenario: str, seed: int, sets: list, lockstep: bool) -> dict:
    session = Session(REPO_ROOT / TREES[tree], scenario, seed=seed, sets=sets, lockstep=lockstep)
    try:
        r = session.run()
    finally:
        session.close()
    keep = ("outcome", "reasons", "time_to_handover_s", "initiation_time_s", "aborts",
            "recoveries", "human_contacts", "min_clearance_m", "sim_time_s", "wall_time_s")
    out = {k: r[k] for k in keep}
    out.update(tree=tree, scenario=scenario, seed=seed, sets=sets,
               abort_reasons=r["abort_reasons"], object_state=r["truth"]["object_state"])
    print(f"  {tree:6s} {scenario:18s} seed {seed} {' '.join(sets):20s} -> {r['outcome']:14s} "
          f"handover {r['time_to_handover_s']} s, init {r['initiation_time_s']} s, "
          f"contacts {r['human_contacts']}, {r['wall_time_s']:.0f} s wall", flush=True)
    print("    " + json.dumps({k: out[k] for k in ("reasons", "abort_reasons", "object_state")}),
          flush=True)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="bench/results/handover.json")
    ap.add_argument("--trees", nargs="+", default=["open", "closed"], choices=sorted(TREES))
    ap.add_argument("--scenarios", nargs="*", default=["static-pinch", "palm", "side-left",
                                                       "move-after-start"])
    ap.add_argument("--objects", nargs="*", default=[],
                    help="YCB objects for the Table I sweep ('all' = the 13 of the paper)")
    ap.add_argument("--seeds", type=int, default=1, help="seeds per scenario (0..N-1)")
    ap.add_argument("--object-seeds", type=int, default=1, help="seeds per object")
    ap.add_argument("--object-trees", nargs="+", default=["open"], choices=sorted(TREES),
                    help="trees for the per-object sweep")
    ap.add_argument("--object-set", action="append", default=[], metavar="K=V",
                    help="extra --set for the per-object runs (e.g. executive.time_limit_s=15)")
    ap.add_argument("--concurrent", action="store_true", help="concurrent perception threads")
    args = ap.parse_args()
    lockstep = not args.concurrent
    objects = OBJECTS if args.objects == ["all"] else args.objects
    t0 = time.time()
    runs = []
    print("scenarios:", flush=True)
    for tree in args.trees:
        for scenario in args.scenarios:
            for seed in range(args.seeds):
                runs.append(one_run(tree, scenario, seed, [], lockstep))
    object_runs = []
    if objects:
        print("objects (static-pinch):", flush=True)
    for tree in args.object_trees:
        for obj in objects:
            for seed in range(args.object_seeds):
                object_runs.append(one_run(tree, "static-pinch", seed,
                                           [f"object={obj}"] + args.object_set, lockstep))

    scen_out = {}
    for tree in args.trees:
        for scenario in args.scenarios:
            rs = [r for r in runs if r["tree"] == tree and r["scenario"] == scenario]
            scen_out[f"{tree}/{scenario}"] = {
                "outcomes": {o: sum(r["outcome"] == o for r in rs) for o in OUTCOMES},
                "time_to_handover_s": stats([r["time_to_handover_s"] for r in rs]),
                "initiation_time_s": stats([r["initiation_time_s"] for r in rs]),
                "aborts": [r["aborts"] for r in rs],
                "human_contacts": sum(r["human_contacts"] for r in rs),
                "min_clearance_m": min(r["min_clearance_m"] for r in rs),
            }
    obj_out = {}
    for tree in (args.object_trees if objects else []):
        table = {}
        for obj in objects:
            rs = [r for r in object_runs if r["tree"] == tree and r["sets"][0] == f"object={obj}"]
            n = len(rs)
            table[obj] = {
                "runs": n,
                "percent": {o: round(100.0 * sum(r["outcome"] == o for r in rs) / n, 1)
                            for o in OUTCOMES},
                "paper_percent": dict(zip(OUTCOMES[:4], PAPER_TABLE_I[obj])),
                "time_to_handover_s": stats([r["time_to_handover_s"] for r in rs]),
                "human_contacts": sum(r["human_contacts"] for r in rs),
            }
        if objects:
            every = [r for r in object_runs if r["tree"] == tree]
            table["overall"] = {
                "runs": len(every),
                "percent": {o: round(100.0 * sum(r["outcome"] == o for r in every) / len(every), 1)
                            for o in OUTCOMES},
                "paper_percent": {"success": 81.9, "safety_stop": 5.8, "grasp_fail": 10.8,
                                  "detection_fail": 1.5},
            }
        obj_out[tree] = table

    init = stats([r["initiation_time_s"] for r in runs + object_runs
                  if r["initiation_time_s"] is not None])
    result = {
        "bench": "handover",
        "command": " ".join([Path(sys.argv[0]).as_posix()] + sys.argv[1:]),
        "mode": "lockstep" if lockstep else "concurrent",
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
        "initiation": {**init, "goal_s": round(5 / 30, 4), "paper_min_s": 0.19563,
                       "ratio_median_to_goal": (round(init["median"] / (5 / 30), 3)
                                                if init["median"] is not None else None)},
        "scenarios": scen_out,
        "objects": obj_out,
        "runs": runs + object_runs,
        "wall_time_s": round(time.time() - t0, 1),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out} ({result['wall_time_s']} s)")
    print(json.dumps({"initiation": result["initiation"],
                      "time_to_handover_median_s": {k: v["time_to_handover_s"]["median"]
                                                    for k, v in scen_out.items()}}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
