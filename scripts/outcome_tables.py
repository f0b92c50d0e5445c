"""The measured tables of docs/outcomes.md: open-loop runs of boxes and L shapes over seeds,
object-centric against full-state, per output (issue 23, "Science to measure").

Each *arm* is one ``ocgp experiment`` command line; the script runs it for every seed, one run
at a time (a subprocess each, one BLAS thread), into ``OUT/<arm>/seed<s>`` (a complete run
directory already there is kept: the script resumes), then prints one markdown table per arm:
for each output and subset (``prequential``, the probe; ``reprobe``, after the relocation),
the mean over seeds of RMSE, NMSE and NLPD of both models (``metrics.json`` ``per_output``),
and the goal of issue 23 checked seed by seed: the object-centric displacement NMSE (the mean
of dx, dy, dyaw) at most half the full-state one after the relocation. ``--compare A B``
prints arm ``A`` against arm ``B`` (same data, other model options: symmetry, action inputs)
for the object-centric model, seed by seed.

Run: ``.venv/bin/python scripts/outcome_tables.py --seeds 0-9 --arms box_td box_d``
(``--list`` names the arms and their commands).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

TD = ["--set", "gp.outcome=tip+displacement"]
D = ["--set", "gp.outcome=displacement"]
SQUARE = ["--set", "box_half_extents=[0.035,0.035,0.08]"]
SHAPES = ["--objects", "3", "--set", 'shapes=["box","lshape","box"]']
SYM = ["--set", "gp.symmetry=true"]
ACT = ["--set", "gp.action_inputs=true"]
FAN = ["--set", "probe=fan"]

ARMS: dict[str, list[str]] = {
    "box_td": ["single", "--object", "box", *TD],
    "box_d": ["single", "--object", "box", *D],
    "lshape_td": ["single", "--object", "lshape", *TD],
    "lshape_d": ["single", "--object", "lshape", *D],
    "multi_td": ["multi", *SHAPES, *TD],
    "multi_d": ["multi", *SHAPES, *D],
    "multi_gap_td": ["multi", *SHAPES, "--set", "shape_gap=0.06", *TD],
    "box_d_sym": ["single", "--object", "box", *D, *SYM],
    "square_d": ["single", "--object", "box", *SQUARE, *D],
    "square_d_sym": ["single", "--object", "box", *SQUARE, *D, *SYM],
    "box_fan_d": ["single", "--object", "box", *FAN, *D],
    "box_fan_d_act": ["single", "--object", "box", *FAN, *D, *ACT],
    "box_fan_d_act1": ["single", "--object", "box", *FAN, *D, *ACT,
                       "--set", "gp.action_scale=0.01"],
    "box_d_act": ["single", "--object", "box", *D, *ACT],
    "box_d_act_sym": ["single", "--object", "box", *D, *ACT, *SYM],
    "square_d_act": ["single", "--object", "box", *SQUARE, *D, *ACT],
    "square_d_act_sym": ["single", "--object", "box", *SQUARE, *D, *ACT, *SYM],
    "lshape_fan_d": ["single", "--object", "lshape", *FAN, *D],
    "lshape_fan_d_act": ["single", "--object", "lshape", *FAN, *D, *ACT],
}
"""Each arm's ``ocgp experiment`` arguments (seed, output and rendering are added)."""

MODELS = ("object_centric", "full_state")
RMSE_SCALE = {"m": ("mm", 1000.0), "rad": ("deg", 180.0 / np.pi)}
"""The unit an RMSE is shown in, per SI unit (NMSE has none; NLPD is of the SI density)."""
SUBSETS = ("prequential", "reprobe")
DISPLACEMENT = ("dx", "dy", "dyaw")


def seeds(text: str) -> list[int]:
    """``"0-9"`` or ``"0,3,5"`` as a list of seeds."""
    if "-" in text:
        lo, hi = (int(v) for v in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(v) for v in text.split(",")]


def run_arm(arm: str, seed_list: list[int], out: Path, ocgp: str) -> list[dict[str, Any]]:
    """Every seed's ``metrics.json`` of ``arm``, running the seeds not yet complete."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    found = []
    for seed in seed_list:
        run = out / arm / f"seed{seed}"
        metrics = run / "metrics.json"
        if not (metrics.exists() and json.loads(metrics.read_text()).get("figures")
                in ("written", "failed")):
            argv = [ocgp, "experiment", *ARMS[arm], "--seed", str(seed), "--set",
                    "render=false", "--out", str(run), "--overwrite", "--quiet"]
            print("$", " ".join(argv[1:]), file=sys.stderr, flush=True)
            done = subprocess.run(argv, env=env, capture_output=True, text=True)
            if done.returncode != 0:
                print(done.stderr.strip().splitlines()[-1:], file=sys.stderr)
                continue
        found.append({**json.loads(metrics.read_text()), "seed": seed})
    return found


def score(m: dict[str, Any], model: str, subset: str, output: str, key: str) -> float:
    value = m["per_output"][model][subset].get(output, {}).get(key)
    return float("nan") if value is None else float(value)


def seed_range(runs: list[dict[str, Any]]) -> str:
    """The seeds of ``runs`` as ``"0-9"`` when contiguous, else listed."""
    got = sorted(int(m["seed"]) for m in runs)
    if got == list(range(got[0], got[-1] + 1)):
        return f"{got[0]}-{got[-1]}"
    return ", ".join(map(str, got))


def displacement_nmse(m: dict[str, Any], model: str, subset: str = "reprobe") -> float:
    """The mean NMSE of dx, dy and dyaw (the goal's "displacement NMSE")."""
    return float(np.mean([score(m, model, subset, o, "nmse") for o in DISPLACEMENT]))


def table(arm: str, runs: list[dict[str, Any]]) -> str:
    """The markdown table of one arm: mean over seeds per output, subset and model."""
    outputs = [o for o in runs[0]["per_output"]["units"]]
    lines = [f"**{arm}** (`ocgp experiment {shlex.join(ARMS[arm])}`, seeds "
             f"{seed_range(runs)}; mean over seeds; RMSE in mm and deg, NLPD of m and rad)", "",
             "| output | subset | OC RMSE | FS RMSE | OC NMSE | FS NMSE | OC NLPD | FS NLPD |",
             "|---|---|---|---|---|---|---|---|"]
    units = runs[0]["per_output"]["units"]
    for output in outputs:
        for subset in SUBSETS:
            cells = []
            for key in ("rmse", "nmse", "nlpd"):
                for model in MODELS:
                    v = np.nanmean([score(m, model, subset, output, key) for m in runs])
                    scale = (RMSE_SCALE[units[output]][1] if key == "rmse" else 1.0)
                    cells.append(f"{v * scale:.3g}")
            unit = RMSE_SCALE[units[output]][0]
            lines.append(f"| {output} ({unit}) | {subset} | " + " | ".join(cells) + " |")
    if "dx" in outputs:
        for subset, what in (("reprobe", "after relocation"),
                             ("reprobe_contact", "after relocation, objects the end effector "
                                                 "touched")):
            ratios = [displacement_nmse(m, "object_centric", subset)
                      / displacement_nmse(m, "full_state", subset) for m in runs]
            met = sum(r <= 0.5 for r in ratios)
            lines += ["", f"Displacement NMSE {what}, OC / FS per seed: "
                      + ", ".join(f"{r:.2f}" for r in ratios)
                      + f"; at most 0.5 in {met} of {len(runs)} seeds."]
    return "\n".join(lines)


def compare(a: str, b: str, ra: list[dict[str, Any]], rb: list[dict[str, Any]]) -> str:
    """Object-centric ``a`` against ``b`` on the same seeds: per output, mean NMSE and NLPD
    of both after the relocation and during the probe, and in how many seeds ``a`` is better."""
    n = min(len(ra), len(rb))
    lines = [f"**{a} vs {b}** (object-centric, seeds {seed_range(ra[:n])})", "",
             f"| output | subset | NMSE {a} | NMSE {b} | NLPD {a} | NLPD {b} | "
             f"seeds NMSE {a} < {b} |", "|---|---|---|---|---|---|---|"]
    for output in [o for o in ra[0]["per_output"]["units"] if o != "tip"]:
        for subset in SUBSETS:
            na = [score(m, "object_centric", subset, output, "nmse") for m in ra[:n]]
            nb = [score(m, "object_centric", subset, output, "nmse") for m in rb[:n]]
            la = [score(m, "object_centric", subset, output, "nlpd") for m in ra[:n]]
            lb = [score(m, "object_centric", subset, output, "nlpd") for m in rb[:n]]
            wins = sum(x < y for x, y in zip(na, nb, strict=True))
            lines.append(f"| {output} | {subset} | {np.mean(na):.4g} | {np.mean(nb):.4g} | "
                         f"{np.mean(la):.4g} | {np.mean(lb):.4g} | {wins} of {n} |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--arms", nargs="*", default=[])
    parser.add_argument("--compare", nargs=2, action="append", default=[], metavar=("A", "B"))
    parser.add_argument("--out", type=Path, default=Path("runs/outcomes"))
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args()
    if args.list:
        for arm, argv in ARMS.items():
            print(f"{arm}: ocgp experiment {shlex.join(argv)}")
        return 0
    ocgp = str(Path(sys.executable).with_name("ocgp"))
    seed_list = seeds(args.seeds)
    done: dict[str, list[dict[str, Any]]] = {}
    for arm in [*args.arms, *(x for pair in args.compare for x in pair)]:
        if arm not in done:
            done[arm] = run_arm(arm, seed_list, args.out, ocgp)
    for arm in args.arms:
        if done[arm]:
            print(table(arm, done[arm]), end="\n\n")
    for a, b in args.compare:
        if done[a] and done[b]:
            print(compare(a, b, done[a], done[b]), end="\n\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
