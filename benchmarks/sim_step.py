"""Environment steps per second of TabletopPushEnv for 1 and 5 bottles, and the real-time factor.

One step is one quasi-static action: a 2 cm end-effector move followed by the wait for rest. The
episode is a probing sweep like the experiments': the end effector goes back and forth across the
table along lines through the bottles, so most steps push or tip a bottle (the rest move in free
space, which is faster). Target: median 5-bottle step under 5 ms.

    .venv/bin/python benchmarks/sim_step.py [--steps 300] [--timestep 0.005]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ocgp.sim import ObjectSpec, SceneConfig, TabletopPushEnv


def _scene(n_objects: int) -> list[ObjectSpec]:
    if n_objects == 1:
        return [ObjectSpec.tipping(x=0.0, y=0.0)]
    xs = np.linspace(-0.16, 0.16, n_objects)
    specs = []
    for i, x in enumerate(xs):
        maker = ObjectSpec.tipping if i % 2 == 0 else ObjectSpec.pushing
        specs.append(maker(x=float(x), y=0.05 * (-1) ** i, name=f"b{i}"))
    return specs


def _sweep_actions(n_steps: int, step: float, rng: np.random.Generator) -> np.ndarray:
    """Mostly +-x pushes with a small random y component, as a probing path would."""
    actions = np.zeros((n_steps, 2))
    direction = 1.0
    for k in range(n_steps):
        if k % 30 == 29:
            direction = -direction
        actions[k] = [direction * step, rng.normal(0.0, 0.3 * step)]
    return actions


def bench(n_objects: int, n_steps: int, timestep: float | None) -> dict[str, float]:
    scene = SceneConfig(objects=_scene(n_objects))
    env = TabletopPushEnv(scene if timestep is None else scene.replace(timestep=timestep), seed=0)
    rng = np.random.default_rng(0)
    actions = _sweep_actions(n_steps, 0.02, rng)
    times = np.empty(n_steps)
    contact = np.zeros(n_steps, dtype=bool)
    converged = np.zeros(n_steps, dtype=bool)
    ys = [0.05, -0.05, 0.0]
    sim_time = 0.0
    k = 0
    while k < n_steps:
        env.reset(seed=k, options={"ee_xy": (env.workspace.x_min, ys[(k // 60) % 3])})
        t_start = env.data.time
        for _ in range(60):
            if k >= n_steps:
                break
            t0 = time.perf_counter()
            _, _, _, _, info = env.step(actions[k])
            times[k] = time.perf_counter() - t0
            contact[k] = bool(info["contacts"].any() or info["substeps"] > 40)
            converged[k] = info["converged"]
            k += 1
        sim_time += env.data.time - t_start
    wall = float(times.sum())
    return {
        "median_ms": float(np.median(times) * 1e3),
        "p90_ms": float(np.percentile(times, 90) * 1e3),
        "contact_median_ms": float(np.median(times[contact]) * 1e3) if contact.any() else np.nan,
        "free_median_ms": float(np.median(times[~contact]) * 1e3) if (~contact).any() else np.nan,
        "contact_share": float(contact.mean()),
        "converged_share": float(converged.mean()),
        "steps_per_s": n_steps / wall,
        "real_time_factor": sim_time / wall,
        "timestep": float(env.model.opt.timestep),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--timestep", type=float, default=None)
    args = parser.parse_args()
    print("TabletopPushEnv, 2 cm quasi-static steps on a probing sweep")
    for n in (1, 5):
        r = bench(n, args.steps, args.timestep)
        print(
            f"  {n} object(s): {r['steps_per_s']:7.0f} steps/s | median {r['median_ms']:.2f} ms "
            f"(p90 {r['p90_ms']:.2f}; pushing {r['contact_median_ms']:.2f}, free "
            f"{r['free_median_ms']:.2f}; {100 * r['contact_share']:.0f}% pushing) | "
            f"real-time factor {r['real_time_factor']:.0f}x | "
            f"{100 * r['converged_share']:.0f}% at rest | timestep {r['timestep']} s"
        )
        if n == 5:
            verdict = "meets" if r["median_ms"] < 5.0 else "MISSES"
            print(f"  target: 5-object median step < 5 ms -> {verdict}")


if __name__ == "__main__":
    main()
