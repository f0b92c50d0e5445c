"""Accuracy and cost of the camera estimator (ocgp.world.camera) on the rendered tabletop.

Scenes: ``--scenes`` random five-bottle scenes (``ocgp.sim.random_objects``, seeds 0, 1, ...),
each bottle posed directly (no physics) at a random tilt, uniform in [0, ``--max-tilt``] deg
about a random horizontal axis through its base centre, with its base lifted onto its rim so
it touches the table; one frame per camera and frame size. Bottles partly hidden by others
stay in: the estimator sees what the camera sees. Printed per camera and size: the share of
bottles reported seen, and over the seen ones the base-centre position error (mm: median, p95,
max), the tip-angle error (deg: median, p95, max), the median reported position std (mm), and
the time per estimate (render + fit of five bottles; wall clock, median).

    MUJOCO_GL=egl .venv/bin/python benchmarks/camera_fit.py [--scenes 20] [--max-tilt 20]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import mujoco
import numpy as np

from ocgp.errors import RenderUnavailableError
from ocgp.geometry import tip_angle
from ocgp.geometry.quaternions import quat_from_axis_angle
from ocgp.sim import TabletopPushEnv, random_objects
from ocgp.world.camera import CameraEstimator


def _pose_tilted(env: TabletopPushEnv, rng: np.random.Generator, max_tilt: float) -> None:
    model, data = env.model, env.data
    for i, spec in enumerate(env.object_specs):
        adr = model.jnt_qposadr[model.joint(f"obj{i}_free").id]
        tilt = math.radians(rng.uniform(0.0, max_tilt))
        phi = rng.uniform(-math.pi, math.pi)
        axis = np.array([math.cos(phi), math.sin(phi), 0.0])
        q = quat_from_axis_angle(axis, np.array(tilt))
        yaw = rng.uniform(-math.pi, math.pi)
        spin = np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])
        x, y, z, w = q
        sx, sy, sz, sw = spin
        quat = np.array([w * sx + sw * x + (y * sz - z * sy), w * sy + sw * y + (z * sx - x * sz),
                         w * sz + sw * z + (x * sy - y * sx), w * sw - x * sx - y * sy - z * sz])
        lift = spec.radius * math.sin(tilt)  # resting on the rim, not through the table
        data.qpos[adr:adr + 7] = [spec.x, spec.y, lift, quat[3], *quat[:3]]
    mujoco.mj_forward(model, data)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--max-tilt", type=float, default=20.0, help="deg")
    args = parser.parse_args(argv)
    for camera in ("oblique", "top", "behind"):
        for size in ((480, 640), (240, 320)):
            pos_err, tip_err, std, times = [], [], [], []
            seen_n = total = 0
            for seed in range(args.scenes):
                rng = np.random.default_rng(seed)
                env = TabletopPushEnv(objects=random_objects(rng, 5), seed=seed)
                env.reset()
                _pose_tilted(env, rng, args.max_tilt)
                specs = env.object_specs
                try:
                    est = CameraEstimator(env.model, env.data, camera, env.physics.object_geoms,
                                          [s.radius for s in specs], [s.height for s in specs],
                                          height=size[0], width=size[1])
                except RenderUnavailableError as exc:
                    print(f"camera_fit: no OpenGL, nothing measured: {exc}", file=sys.stderr)
                    return 0
                start = time.perf_counter()
                m = est.estimate()
                times.append(time.perf_counter() - start)
                est.close()
                truth = env.physics.object_poses()
                seen = m.seen
                seen_n += int(seen.sum())
                total += len(seen)
                pos_err += list(np.linalg.norm(m.poses[seen, :3] - truth[seen, :3], axis=1))
                tip_err += list(np.abs(tip_angle(m.poses[seen]) - tip_angle(truth[seen])))
                std += list(np.sqrt(m.cov[seen, 0, 0]))
                env.close()
            pe = np.array(pos_err) * 1e3
            te = np.degrees(np.array(tip_err))
            print(f"{camera:8s} {size[0]}x{size[1]}: seen {seen_n}/{total}; position error mm "
                  f"median {np.median(pe):.2f} p95 {np.percentile(pe, 95):.2f} max {pe.max():.2f};"
                  f" tip error deg median {np.median(te):.2f} p95 {np.percentile(te, 95):.2f} "
                  f"max {te.max():.2f}; reported std mm {np.median(std) * 1e3:.2f}; "
                  f"{np.median(times) * 1e3:.0f} ms per estimate")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
