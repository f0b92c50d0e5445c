"""Behaviour must not change: record experiment runs, then check that the code gives the same.

``record`` runs a fixed set of experiments (planning on the paper and random scenes, seeds
0-9, both safe planners; the open-loop single (tipping, pushing) and multi experiments, seeds
0-4), each in its own process with one BLAS thread, and writes for each run the SHA-256 of
its ``data.npz`` and its ``metrics.json`` without the timing fields. ``check`` runs them
again and compares: ``data.npz`` byte for byte, metrics for equality. It prints one line per
run that differs and a total, and exits 1 if any does.

    python tests/behaviour_check.py record tests/behaviour_baseline.json
    python tests/behaviour_check.py check tests/behaviour_baseline.json

Planning figures are off (they do not touch data or metrics; the open-loop experiments always
draw theirs); ``--jobs`` runs that many at once.
Record and check on the same machine, with the lock's versions: BLAS and MuJoCo pick their
kernels by CPU, so the last bits of a float, and with them the hash, may differ on another
one (a baseline of another machine matched 20 of 55 runs here; the others differed from the
14th digit on). The baseline keeps the CPU and the versions it was recorded with under
``_environment``, and ``check`` says when they differ. Not part of ``make test`` for that
reason (and its 55 runs take minutes).
"""

from __future__ import annotations

import argparse
import fnmatch
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

TIMING = {"wall_s", "planner_ms_median", "planner_ms_p90", "figures"}
"""Metrics that measure time (or say whether figures were drawn), left out of the check."""


def runs() -> dict[str, list[str]]:
    """Name -> ``ocgp`` arguments of every recorded run."""
    out: dict[str, list[str]] = {}
    for scene in ("paper", "random"):
        for model in ("oc", "fs"):
            for seed in range(10):
                out[f"plan-{scene}-{model}-s{seed}"] = [
                    "experiment", "plan", "--scene", scene, "--planner", "safe", "--model",
                    model, "--seed", str(seed), "--set", "figures=false"]
    for seed in range(5):
        for obj in ("tipping", "pushing"):
            out[f"single-{obj}-s{seed}"] = ["experiment", "single", "--object", obj, "--seed",
                                            str(seed)]
        out[f"multi-3-s{seed}"] = ["experiment", "multi", "--seed", str(seed)]
    return out


ENVIRONMENT = "_environment"
"""The baseline's key for the machine and versions it was recorded on (not a run)."""


def environment() -> dict[str, str]:
    """The CPU model and the versions that decide the last bits of a run."""
    from importlib.metadata import PackageNotFoundError, version

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    found = {"cpu": cpu, "python": sys.version.split()[0]}
    for name in ("numpy", "scipy", "mujoco"):
        try:
            found[name] = version(name)
        except PackageNotFoundError:
            found[name] = "absent"
    return found


def _strip(metrics: Any) -> Any:
    if isinstance(metrics, dict):
        return {k: _strip(v) for k, v in metrics.items() if k not in TIMING}
    return metrics


def run_one(name: str, args: list[str], root: Path) -> dict[str, Any]:
    """Run one experiment in a fresh process; its data hash and metrics."""
    out = root / name
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-m", "ocgp.cli", *args, "--out", str(out),
                           "--quiet"], env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    data = (out / "data.npz").read_bytes()
    metrics = json.loads((out / "metrics.json").read_text())
    return {"data_sha256": hashlib.sha256(data).hexdigest(), "metrics": _strip(metrics)}


def run_all(jobs: int, only: str = "*") -> dict[str, dict[str, Any]]:
    table = {k: v for k, v in runs().items() if fnmatch.fnmatch(k, only)}
    results: dict[str, dict[str, Any]] = {}
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ocgp-behaviour-") as tmp, \
            ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {name: pool.submit(run_one, name, args, Path(tmp))
                   for name, args in table.items()}
        for k, (name, future) in enumerate(futures.items(), 1):
            results[name] = future.result()
            print(f"[{k}/{len(table)}] {name}: "
                  f"{results[name].get('error') or results[name]['data_sha256'][:12]}",
                  flush=True)
    print(f"{len(table)} runs in {time.perf_counter() - started:.0f} s")
    return results


def _diff(a: Any, b: Any, prefix: str = "", added: set[str] | None = None) -> str | None:
    """The first baseline value ``a`` that ``b`` changes or drops; keys only ``b`` has (a
    metric added since the baseline) are not a difference, and go into ``added``."""
    if isinstance(a, dict) and isinstance(b, dict):
        if added is not None:
            added.update(f"{prefix}{key}" for key in set(b) - set(a))
        for key in sorted(a):
            if key not in b:
                return f"{prefix}{key}: dropped"
            found = _diff(a[key], b[key], f"{prefix}{key}.", added)
            if found:
                return found
        return None
    return None if a == b else f"{prefix.rstrip('.')}: {a!r} -> {b!r}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=["record", "check"])
    parser.add_argument("baseline", type=Path)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--only", default="*", metavar="GLOB",
                        help="check only the runs whose name matches, e.g. 'plan-paper-*'")
    args = parser.parse_args(argv)
    if args.mode == "record" and args.only != "*":
        parser.error("record writes the whole baseline; --only is for check")
    results = run_all(args.jobs, args.only)
    if args.mode == "record":
        results[ENVIRONMENT] = environment()
        args.baseline.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
        results.pop(ENVIRONMENT)
        print(f"recorded {len(results)} runs in {args.baseline}")
        return 0
    baseline = json.loads(args.baseline.read_text())
    recorded_on = baseline.pop(ENVIRONMENT, None)
    if recorded_on != environment():
        print(f"note: the baseline was recorded on {recorded_on}; this is {environment()}: "
              "last bits may differ for that reason alone")
    bad = 0
    added: set[str] = set()
    baseline = {k: v for k, v in baseline.items() if fnmatch.fnmatch(k, args.only)}
    for name in sorted(set(baseline) | set(results)):
        before, now = baseline.get(name), results.get(name)
        if before is None or now is None:
            print(f"DIFF {name}: {'not in the baseline' if before is None else 'not run'}")
            bad += 1
            continue
        if now.get("error") or before.get("error"):
            print(f"DIFF {name}: error {now.get('error') or before.get('error')}")
            bad += 1
        elif before["data_sha256"] != now["data_sha256"]:
            print(f"DIFF {name}: data.npz differs")
            bad += 1
        elif (found := _diff(before["metrics"], now["metrics"], added=added)) is not None:
            print(f"DIFF {name}: metrics {found}")
            bad += 1
    if added:
        print(f"metrics added since the baseline (not a difference): {', '.join(sorted(added))}")
    print(f"behaviour check: {len(results) - bad} of {len(results)} runs identical "
          "(data.npz bytes, metrics without timing)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
