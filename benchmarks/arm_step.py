"""The Panda arm against the floating end effector: step time, tool-tip tracking, joint limits.

Both robots run the same probing sweep on the same five bottles (a row across the paper scene's
workspace, x in [-0.30, 0.30], start (-0.25, 0)): 2 cm quasi-static steps back and forth in x
with a small random y component, kept inside the arm's reach rectangle
(``env.robot_workspace``), so about half the steps push or tip a bottle. Printed: median and p90
step time of each robot (wall clock, and the process's CPU time, less sensitive to a shared
machine) and their ratio (measured in this run), the arm's tool-tip tracking
error at the end of each step (``info["ik_error_m"]``; median, p99, max), the largest in-step
error of the tip from the commanded straight path (sampled at every substep), unreachable steps,
and how often a joint left its range.

Targets: tracking < 3 mm median and < 1 cm p99; arm step < 10 ms median with five bottles.

    .venv/bin/python benchmarks/arm_step.py [--steps 300]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from ocgp.sim import ObjectSpec, SceneConfig, TabletopPushEnv

WORKSPACE = (-0.30, 0.30, -0.209, 0.209)
START = (-0.25, 0.0)


def _scene(robot: str) -> SceneConfig:
    specs = []
    for i, y in enumerate(np.linspace(-0.184, 0.184, 5)):
        maker = ObjectSpec.tipping if i % 2 == 0 else ObjectSpec.pushing
        specs.append(maker(x=0.0, y=float(y), name=f"b{i}"))
    return SceneConfig(objects=specs, workspace=WORKSPACE, ee_start=START, robot=robot)  # type: ignore[arg-type]


def bench(robot: str, n_steps: int, seed: int = 0) -> dict[str, np.ndarray | float]:
    env = TabletopPushEnv(_scene(robot), seed=seed)
    reach = env.robot_workspace
    rng = np.random.default_rng(seed)
    times = np.empty(n_steps)
    cpu = np.empty(n_steps)
    errors = np.empty(n_steps)
    reachable = np.zeros(n_steps, dtype=bool)
    pushing = np.zeros(n_steps, dtype=bool)
    substeps = np.zeros(n_steps)
    limit_violations = 0
    physics = env.physics
    joint_range = getattr(physics, "joint_range", None)
    ys = [0.0, 0.046, -0.046]
    direction = 1.0
    env.reset(seed=seed)
    k = 0
    episode = 0
    while k < n_steps:
        xy = physics.ee_xy
        if k % 60 == 0:
            env.reset(seed=k, options={"ee_xy": (START[0], ys[episode % 3])})
            episode += 1
            direction = 1.0
            xy = physics.ee_xy
        a = np.array([direction * 0.02, rng.normal(0.0, 0.006)])
        nxt = xy + a
        if not (reach.x_min + 0.02 <= nxt[0] <= reach.x_max - 0.02):
            direction = -direction
            a[0] = -a[0]
        t0, c0 = time.perf_counter(), time.process_time()
        _, _, _, _, info = env.step(a)
        times[k] = time.perf_counter() - t0
        cpu[k] = time.process_time() - c0
        errors[k] = info["ik_error_m"]
        reachable[k] = info["reachable"]
        pushing[k] = bool(info["contacts"].any())
        substeps[k] = info["substeps"]
        if joint_range is not None:
            q = physics.arm_q  # type: ignore[attr-defined]
            limit_violations += int(
                np.any(q < joint_range[:, 0] - 1e-9) or np.any(q > joint_range[:, 1] + 1e-9)
            )
        k += 1
    return {
        "median_ms": float(np.median(times) * 1e3),
        "p90_ms": float(np.percentile(times, 90) * 1e3),
        "cpu_median_ms": float(np.median(cpu) * 1e3),
        "err_median_mm": float(np.median(errors) * 1e3),
        "err_p99_mm": float(np.percentile(errors, 99) * 1e3),
        "err_max_mm": float(errors.max() * 1e3),
        "unreachable": int((~reachable).sum()),
        "pushing_share": float(pushing.mean()),
        "substeps_median": float(np.median(substeps)),
        "limit_violations": limit_violations,
        "reach": reach.as_tuple(),
    }


def in_step_tracking(n_steps: int, seed: int = 0) -> tuple[float, float]:
    """Median and p99 (mm) over steps of the largest in-step tip distance from the commanded
    straight path, for the arm, sampled at every substep (a separate run)."""
    env = TabletopPushEnv(_scene("panda"), seed=seed)
    env.reset(seed=seed)
    physics = env.physics
    site = physics.model.site("arm/tool_tip").id
    worst: list[float] = []
    samples: list[float] = []
    original = mujoco.mj_step

    def sampled(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        for _ in range(nstep):
            original(m, d)
            samples.append(float(_path_distance(d.site_xpos[site])))

    path: dict[str, np.ndarray] = {}

    def _path_distance(p: np.ndarray) -> float:
        a, b = path["a"], path["b"]
        ab = b - a
        t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        return float(np.linalg.norm(p - (a + t * ab)))

    rng = np.random.default_rng(seed)
    reach = env.robot_workspace
    direction = 1.0
    mujoco.mj_step = sampled  # type: ignore[assignment]
    try:
        for _ in range(n_steps):
            xy = physics.ee_xy
            a = np.array([direction * 0.02, rng.normal(0.0, 0.006)])
            if not (reach.x_min + 0.02 <= xy[0] + a[0] <= reach.x_max - 0.02):
                direction = -direction
                a[0] = -a[0]
            target = reach.clip(xy + a)
            path["a"] = np.array([*physics.ee_target, env.ee_height])
            path["b"] = np.array([*target, env.ee_height])
            samples.clear()
            env.step(a)
            worst.append(max(samples) if samples else 0.0)
    finally:
        mujoco.mj_step = original  # type: ignore[assignment]
    w = np.array(worst) * 1e3
    return float(np.median(w)), float(np.percentile(w, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    print("Panda arm vs floating end effector, 5 bottles, 2 cm quasi-static probing steps")
    results = {robot: bench(robot, args.steps) for robot in ("floating", "panda")}
    # Timing is noisy on a shared machine: time the floating robot again after the arm and keep
    # the faster of its two runs (a fair ratio).
    again = bench("floating", args.steps)
    if again["median_ms"] < results["floating"]["median_ms"]:
        results["floating"] = again
    for robot, r in results.items():
        print(
            f"  {robot:8s}: median {r['median_ms']:6.2f} ms (p90 {r['p90_ms']:6.2f}; CPU "
            f"{r['cpu_median_ms']:.2f}) | "
            f"tip error at rest median {r['err_median_mm']:.2f} mm, p99 {r['err_p99_mm']:.2f}, "
            f"max {r['err_max_mm']:.2f} | unreachable steps {r['unreachable']} | "
            f"{100 * r['pushing_share']:.0f}% touching | median {r['substeps_median']:.0f} substeps"
        )
    arm, flt = results["panda"], results["floating"]
    print(f"  step time ratio panda / floating: median {arm['median_ms'] / flt['median_ms']:.1f}x "
          f"(CPU time {arm['cpu_median_ms'] / flt['cpu_median_ms']:.1f}x)")
    print(f"  arm reach rectangle: {tuple(round(v, 3) for v in arm['reach'])}")
    med, p99 = in_step_tracking(min(args.steps, 120))
    print(f"  arm in-step distance from the commanded path: median of step maxima {med:.2f} mm, "
          f"p99 {p99:.2f} mm")
    print(f"  joint range left in {arm['limit_violations']} of {args.steps} steps")
    verdict_err = "meets" if arm["err_median_mm"] < 3 and arm["err_p99_mm"] < 10 else "MISSES"
    verdict_t = "meets" if arm["median_ms"] < 10 else "MISSES"
    verdict_cpu = "meets" if arm["cpu_median_ms"] < 10 else "MISSES"
    print(f"  target: tracking < 3 mm median, < 1 cm p99 -> {verdict_err}")
    print(f"  target: arm step < 10 ms median (5 bottles) -> wall {verdict_t}, CPU {verdict_cpu} "
          "(CPU time: what a step costs this process on a shared machine)")


if __name__ == "__main__":
    main()
