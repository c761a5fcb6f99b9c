"""The handover benchmark: trees x scenarios x seeds (and the paper's Table I), one summary.

    from h2r_bt.benchmark import plan, check_inputs, run_all, summarize, table_text
    specs = plan(["trees/handover.yaml"], ["static-pinch"], seeds=2)
    check_inputs(specs)                      # bad tree / scenario / --set: H2RError, no physics
    records = run_all(specs, lockstep=True, jobs=2, progress=print)
    summary = summarize(records, specs)      # per group: outcome rates, medians, p90, contacts
    print(table_text(summary))

Every run is a full simulated handover (:class:`h2r_bt.runner.Session`, or any factory with
the same signature). A run is one :class:`RunSpec`; its :func:`run_one` record keeps the
outcome, the reasons, the times and the truth counts. Runs are grouped by (tree, scenario,
object): :func:`summarize` gives each group its outcome rates (fractions of its runs), the median
and tail of the time to handover (successful runs) and of the initiation time (runs where the arm
moved), the aborts and the human contacts -- which must be 0. Table-I mode (:func:`table1_specs`)
presents every object of ``sim/objects.yaml`` like ``bench.yaml`` ``table1.scenario``; its summary
sets our percentages next to the paper's (Rosenberger et al., Table I: 520 handovers, 81.9 %
success, 5.8 % safety stop, 10.8 % grasp fail, 1.5 % detection fail).

Defaults and the paper's figures live in ``h2r_bt/config/bench.yaml``. :func:`write_json` writes
the result atomically (a temporary file in the same folder, then a rename): a failed or
interrupted benchmark leaves the previous file as it was.
"""

from __future__ import annotations

import json
import math
import os
import platform
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence

from h2r_bt.config import REPO_ROOT, load_config
from h2r_bt.errors import H2RError

SCHEMA_VERSION = 1
# what a run's record keeps of Session.result()
KEEP = ("outcome", "reasons", "time_to_handover_s", "initiation_time_s",
        "initiation_from_window_s", "aborts", "abort_reasons", "recoveries", "human_contacts",
        "max_contact_force_n", "min_clearance_m", "sim_time_s", "wall_time_s", "timed_out")


def bench_config(overrides: Iterable[str] = ()) -> dict:
    """``h2r_bt/config/bench.yaml`` with ``key.path=value`` overrides."""
    return load_config("bench", overrides)


@dataclass(frozen=True)
class RunSpec:
    """One run: a tree file, a scenario, a seed, the ``--set`` overrides (``object`` for a
    Table-I run is one of them; ``obj`` names it for grouping)."""

    tree: str
    scenario: str
    seed: int = 0
    sets: tuple = ()
    obj: Optional[str] = None
    table1: bool = False

    @property
    def group(self) -> tuple:
        return (self.tree, self.scenario, self.obj)

    def label(self) -> str:
        extra = f" object={self.obj}" if self.obj else ""
        return f"{Path(self.tree).stem} {self.scenario}{extra} seed {self.seed}"


# --- planning and input checks ---------------------------------------------------------------

def resolve_tree(name: str, cfg: dict) -> str:
    """A short name of ``bench.yaml`` ``trees`` (``open``) or a tree file path, as given."""
    trees = cfg["trees"]
    if name in trees:
        return str(trees[name])
    return name


def object_names() -> list:
    """The objects of ``sim/objects.yaml`` in its order (the paper's Table I order)."""
    from sim.objects import load_catalogue

    return list(load_catalogue().names)


def plan(trees: Sequence[str], scenarios: Sequence[str], seeds: int,
         sets: Sequence[str] = ()) -> list:
    """Every tree x scenario x seed 0..seeds-1, with the same ``sets``."""
    if seeds < 1:
        raise H2RError(f"--seeds {seeds}: need at least 1")
    return [RunSpec(t, s, seed, tuple(sets)) for t in trees for s in scenarios
            for seed in range(seeds)]


def table1_specs(trees: Sequence[str], runs: int, sets: Sequence[str] = (),
                 objects: Optional[Sequence[str]] = None, cfg: Optional[dict] = None) -> list:
    """Table-I mode: each object (default: all of sim/objects.yaml) presented ``runs`` times
    (seeds 0..runs-1) like ``table1.scenario``, per tree."""
    cfg = cfg or bench_config()
    if runs < 1:
        raise H2RError(f"--runs {runs}: need at least 1")
    if any(s.partition("=")[0].strip() == "object" for s in sets):
        raise H2RError("--set object=...: Table-I mode presents every object itself "
                       "(use --objects to choose them)")
    known = object_names()
    objects = list(objects) if objects else known
    unknown = [o for o in objects if o not in known]
    if unknown:
        raise H2RError(f"unknown object '{unknown[0]}' (sim/objects.yaml: {', '.join(known)})")
    scenario = str(cfg["table1"]["scenario"])
    return [RunSpec(t, scenario, seed, (f"object={o}",) + tuple(sets), obj=o, table1=True)
            for t in trees for o in objects for seed in range(runs)]


def check_inputs(specs: Sequence[RunSpec]) -> None:
    """Load every distinct tree, scenario and override set the way :class:`Session` will, but
    without building a world: a bad input is an H2RError before any run starts."""
    from h2r_bt import loader
    from h2r_bt.runner import split_overrides
    from sim.scenarios import load_scenario

    if not specs:
        raise H2RError("nothing to run: name a scenario, or use --table1")
    seen = set()
    for spec in specs:
        key = (spec.tree, spec.scenario, spec.sets)
        if key in seen:
            continue
        seen.add(key)
        ov = split_overrides(spec.sets)
        executive = load_config("executive", ov.executive)
        loader.load(spec.tree, ov.tree)
        load_scenario(spec.scenario, ov.scenario)
        load_config("robot", ov.robot)
        load_config("perception", list(executive["perception_overrides"] or []) + ov.perception)


# --- running ---------------------------------------------------------------------------------

def _default_factory(tree, scenario, seed, sets, lockstep):
    from h2r_bt.runner import Session

    return Session(tree, scenario, seed=seed, sets=sets, lockstep=lockstep)


def run_one(spec: RunSpec, lockstep: bool, factory: Optional[Callable] = None) -> dict:
    """Run one spec to completion; its record. A run that breaks (not a user error) is
    outcome ``error`` with the exception as its reason; an H2RError propagates."""
    factory = factory or _default_factory
    session = factory(spec.tree, spec.scenario, spec.seed, list(spec.sets), lockstep)
    try:
        try:
            result = session.run()
        except H2RError:
            raise
        except Exception as exc:  # a broken run is a result, the benchmark goes on
            result = {"outcome": "error", "reasons": [f"{type(exc).__name__}: {exc}"]}
    finally:
        session.close()
    record = {k: _finite(result.get(k)) for k in KEEP}
    record["object_state"] = (result.get("truth") or {}).get("object_state")
    record.update(tree=spec.tree, scenario=spec.scenario, seed=spec.seed, sets=list(spec.sets),
                  object=spec.obj, table1=spec.table1)
    return record


def _finite(value):
    """JSON has no inf/nan: a non-finite float (e.g. no human, so no clearance) becomes None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


class WorkerDied(H2RError):
    """A worker process of ``--jobs`` died (killed, out of memory): the benchmark is incomplete."""

    exit_code = 1


def _job(args):
    """Worker side of :func:`run_all`. A user error travels back as its text: exceptions with
    their own constructors (LocatedError) do not survive pickling, and an unpicklable result
    would break the whole pool."""
    spec, lockstep, factory = args
    try:
        return run_one(spec, lockstep, factory)
    except H2RError as exc:
        return {"user_error": str(exc)}


def progress_line(i: int, n: int, rec: dict) -> str:
    """``[3/26] handover static-pinch seed 0 -> success  handover 4.210 s ...``"""
    def fmt(v, unit="s"):
        return "-" if v is None else f"{v:.3f} {unit}"

    spec = RunSpec(rec["tree"], rec["scenario"], rec["seed"], tuple(rec["sets"]), rec["object"])
    wall = rec.get("wall_time_s")
    return (f"[{i}/{n}] {spec.label()} -> {rec['outcome']:<14} handover "
            f"{fmt(rec['time_to_handover_s'])}, init {fmt(rec['initiation_time_s'])}, aborts "
            f"{rec['aborts'] if rec['aborts'] is not None else '-'}, contacts "
            f"{rec['human_contacts'] if rec['human_contacts'] is not None else '-'}"
            + ("" if wall is None else f" ({wall:.0f} s wall)"))


def run_all(specs: Sequence[RunSpec], lockstep: bool, jobs: int = 1,
            progress: Optional[Callable[[str], None]] = None,
            factory: Optional[Callable] = None) -> list:
    """Run every spec (``jobs`` > 1: that many worker processes); records in spec order.
    ``progress`` gets one line per finished run. ``factory(tree, scenario, seed, sets,
    lockstep)`` builds a session (default :class:`h2r_bt.runner.Session`; with ``jobs`` > 1 it
    must be picklable)."""
    if jobs < 1:
        raise H2RError(f"--jobs {jobs}: need at least 1")
    n = len(specs)
    records: list = [None] * n
    if jobs == 1:
        for i, spec in enumerate(specs):
            records[i] = run_one(spec, lockstep, factory)
            if progress:
                progress(progress_line(i + 1, n, records[i]))
        return records
    # spawn: each worker starts clean (no forked EGL contexts, threads or locks)
    with ProcessPoolExecutor(max_workers=min(jobs, n), mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(_job, (spec, lockstep, factory)): i for i, spec in enumerate(specs)}
        done = 0
        try:
            for future in as_completed(futures):
                i = futures[future]
                try:
                    record = future.result()
                except BrokenProcessPool as exc:
                    raise WorkerDied(f"a benchmark worker process died ({exc}); {done} of {n} "
                                     "runs had finished, nothing written") from None
                if "user_error" in record:
                    raise H2RError(record["user_error"])
                done += 1
                records[i] = record
                if progress:
                    progress(progress_line(done, n, record))
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return records


# --- aggregation -----------------------------------------------------------------------------

def stats(values: Iterable, percentile: float) -> dict:
    """n, median, the ``percentile`` (linear interpolation, as numpy), p99, min, max of the
    values that are not None; all None when there are none."""
    v = sorted(float(x) for x in values if x is not None)
    tail = f"p{percentile:g}"
    if not v:
        return {"n": 0, "median": None, tail: None, "p99": None, "min": None, "max": None}

    def pct(q: float) -> float:
        pos = (len(v) - 1) * q / 100.0
        lo, hi = math.floor(pos), math.ceil(pos)
        return v[lo] + (v[hi] - v[lo]) * (pos - lo)

    return {"n": len(v), "median": round(pct(50.0), 4), tail: round(pct(percentile), 4),
            "p99": round(pct(99.0), 4), "min": round(v[0], 4), "max": round(v[-1], 4)}


def rates(records: Sequence[dict], outcomes: Sequence[str]) -> dict:
    """Fraction of the runs per outcome (an outcome outside ``outcomes`` counts as error)."""
    n = len(records)
    counts = {o: 0 for o in outcomes}
    for r in records:
        counts[r["outcome"] if r["outcome"] in counts else "error"] += 1
    return {o: (counts[o] / n if n else None) for o in outcomes}


def group_summary(records: Sequence[dict], cfg: dict) -> dict:
    """One group's figures (see the module docstring)."""
    outcomes, p = list(cfg["outcomes"]), float(cfg["percentile"])
    r0 = records[0]
    contacts = [r["human_contacts"] for r in records if r["human_contacts"] is not None]
    clearance = [r["min_clearance_m"] for r in records if r["min_clearance_m"] is not None]
    aborts = [r["aborts"] for r in records if r["aborts"] is not None]
    rate = rates(records, outcomes)
    return {
        "tree": r0["tree"], "scenario": r0["scenario"], "object": r0["object"],
        "table1": bool(r0["table1"]), "runs": len(records),
        "counts": {o: sum(1 for r in records if (r["outcome"] if r["outcome"] in outcomes
                                                 else "error") == o) for o in outcomes},
        "rates": rate,
        "percent": {o: round(100.0 * v, 1) for o, v in rate.items()},
        "time_to_handover_s": stats([r["time_to_handover_s"] for r in records
                                     if r["outcome"] == "success"], p),
        "initiation_time_s": stats([r["initiation_time_s"] for r in records], p),
        "aborts": {"total": sum(aborts), "runs_with_aborts": sum(1 for a in aborts if a > 0)},
        "human_contacts": sum(contacts),
        "min_clearance_m": min(clearance) if clearance else None,
    }


def summarize(records: Sequence[dict], cfg: Optional[dict] = None) -> dict:
    """Groups (tree, scenario, object) in first-seen order, the Table-I comparison per tree,
    the initiation time over all runs, and totals."""
    cfg = cfg or bench_config()
    groups: dict = {}
    for r in records:
        groups.setdefault((r["tree"], r["scenario"], r["object"]), []).append(r)
    out_groups = [group_summary(rs, cfg) for rs in groups.values()]

    t1cfg = cfg["table1"]
    cols = list(t1cfg["paper_columns"])
    table1: dict = {}
    for tree in dict.fromkeys(r["tree"] for r in records if r["table1"]):
        rows = {}
        for g in out_groups:
            if g["table1"] and g["tree"] == tree:
                paper = t1cfg["paper"].get(g["object"])
                rows[g["object"]] = {"runs": g["runs"], "percent": g["percent"],
                                     "paper_percent": (dict(zip(cols, paper)) if paper else None)}
        every = [r for r in records if r["table1"] and r["tree"] == tree]
        overall = group_summary(every, cfg)
        rows["overall"] = {"runs": len(every), "percent": overall["percent"],
                           "paper_percent": dict(zip(cols, t1cfg["paper"]["overall"])),
                           "human_contacts": overall["human_contacts"]}
        table1[tree] = {"scenario": str(t1cfg["scenario"]), "rows": rows,
                        "paper_trials_per_object": int(t1cfg["paper_trials_per_object"])}

    ini = cfg["initiation"]
    goal = float(ini["window_frames"]) / float(ini["camera_fps"])
    init = stats([r["initiation_time_s"] for r in records], float(cfg["percentile"]))
    return {
        "groups": out_groups,
        "table1": table1,
        "initiation": {**init, "goal_s": round(goal, 4), "paper_min_s": float(ini["paper_min_s"]),
                       "ratio_median_to_goal": (round(init["median"] / goal, 3)
                                                if init["median"] is not None else None)},
        "totals": {"runs": len(records),
                   "errors": sum(1 for r in records if r["outcome"] not in cfg["outcomes"]
                                 or r["outcome"] == "error"),
                   "human_contacts": sum(r["human_contacts"] or 0 for r in records)},
    }


# --- output ----------------------------------------------------------------------------------

def _pct(v) -> str:
    return "-" if v is None else f"{100.0 * v:.1f}"


def _num(v, digits=2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def table_text(summary: dict, cfg: Optional[dict] = None) -> str:
    """The printed tables: one row per group; then, for Table-I runs, ours next to the paper's."""
    cfg = cfg or bench_config()
    p = f"p{float(cfg['percentile']):g}"
    lines = []
    head = (f"{'tree':<24} {'scenario':<18} {'object':<10} {'runs':>4}  {'succ%':>6} {'stop%':>6} "
            f"{'grasp%':>6} {'detect%':>7} {'error%':>6}  {'handover med/' + p + ' s':>19} "
            f"{'init med s':>10} {'aborts':>6} {'contacts':>8}")
    lines += [head, "-" * len(head)]
    for g in summary["groups"]:
        r, h = g["rates"], g["time_to_handover_s"]
        lines.append(
            f"{Path(g['tree']).stem:<24} {g['scenario']:<18} {g['object'] or '-':<10} "
            f"{g['runs']:>4}  {_pct(r['success']):>6} {_pct(r['safety_stop']):>6} "
            f"{_pct(r['grasp_fail']):>6} {_pct(r['detection_fail']):>7} {_pct(r['error']):>6}  "
            f"{_num(h['median']) + ' / ' + _num(h[p]):>19} "
            f"{_num(g['initiation_time_s']['median'], 3):>10} {g['aborts']['total']:>6} "
            f"{g['human_contacts']:>8}")
    for tree, t in summary["table1"].items():
        lines += ["", f"Table I ({Path(tree).stem}, objects presented like {t['scenario']}): "
                      f"ours % | paper % ({t['paper_trials_per_object']} trials per object)"]
        sub = (f"{'object':<11} {'runs':>4}  {'succ':>5} {'stop':>5} {'grasp':>5} {'detect':>6} "
               f"{'error':>5} | {'succ':>5} {'stop':>5} {'grasp':>5} {'detect':>6}")
        lines += [sub, "-" * len(sub)]
        for name, row in t["rows"].items():
            o, pp = row["percent"], row["paper_percent"] or {}
            paper = " ".join(f"{pp[c]:>{w}.1f}" if c in pp else f"{'-':>{w}}" for c, w in
                             (("success", 5), ("safety_stop", 5), ("grasp_fail", 5),
                              ("detection_fail", 6)))
            lines.append(f"{name:<11} {row['runs']:>4}  {o['success']:>5.1f} {o['safety_stop']:>5.1f} "
                         f"{o['grasp_fail']:>5.1f} {o['detection_fail']:>6.1f} {o['error']:>5.1f} | "
                         f"{paper}")
    ini = summary["initiation"]
    lines += ["", f"initiation time: median {_num(ini['median'], 3)} s over {ini['n']} runs "
                  f"(goal {ini['goal_s']:.3f} s = window / fps; paper's fastest "
                  f"{ini['paper_min_s']:.3f} s)"]
    tot = summary["totals"]
    lines.append(f"runs: {tot['runs']}, broken (error): {tot['errors']}, human contacts: "
                 f"{tot['human_contacts']}" + ("" if tot["human_contacts"] == 0
                                               else "  <-- MUST BE 0"))
    return "\n".join(lines)


def result_document(specs: Sequence[RunSpec], records: Sequence[dict], summary: dict, *,
                    command: str, lockstep: bool, jobs: int, sets: Sequence[str],
                    wall_time_s: float) -> dict:
    """The ``--out`` JSON (schema ``version`` 1): what ran, how, the summary and every run."""
    return {
        "bench": "handover",
        "version": SCHEMA_VERSION,
        "command": command,
        "mode": "lockstep" if lockstep else "concurrent",
        "jobs": jobs,
        "sets": list(sets),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
        "git": git_state(),
        "trees": list(dict.fromkeys(s.tree for s in specs)),
        "scenarios": list(dict.fromkeys(s.scenario for s in specs if not s.table1)),
        "table1_objects": list(dict.fromkeys(s.obj for s in specs if s.table1)),
        **summary,
        "runs": list(records),
        "wall_time_s": round(wall_time_s, 1),
    }


def git_state() -> Optional[dict]:
    """The commit the benchmark ran on and the files that differed from it (uncommitted work
    changes results); None outside a git checkout."""
    import subprocess

    try:
        run = lambda *a: subprocess.run(["git", *a], cwd=REPO_ROOT, capture_output=True,  # noqa: E731
                                        text=True, timeout=10, check=True).stdout
        commit = run("rev-parse", "HEAD").strip()
        dirty = [line[3:] for line in run("status", "--porcelain", "--untracked-files=no").splitlines()]
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "modified": dirty}


def check_out_path(path: str) -> Path:
    """An ``--out`` that can be written: not a folder; its folder is made if missing."""
    out = Path(path)
    if out.is_dir():
        raise H2RError(f"--out {path}: is a folder, expected a .json file path")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise H2RError(f"--out {path}: cannot create its folder: {exc.strerror}") from None
    if not os.access(out.parent, os.W_OK):
        raise H2RError(f"--out {path}: folder {out.parent} is not writable")
    return out


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` as JSON atomically: a temporary file beside ``path``, flushed and synced,
    then renamed over it. On any failure the temporary file is removed and ``path`` is left as
    it was."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=str(path.parent), prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, indent=1, allow_nan=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


__all__ = ["RunSpec", "bench_config", "resolve_tree", "object_names", "plan", "table1_specs",
           "check_inputs", "run_one", "run_all", "stats", "rates", "group_summary", "summarize",
           "table_text", "result_document", "check_out_path", "write_json", "progress_line"]
