"""Where a planning episode's predictive variance comes from, and what its coverage would be
without each part (docs/uncertainty.md, "Why the planning coverage is wide").

For every prequential observation of the object-centric model (the ones the calibration
report scores: a seen object within the interaction radius, predicted just before it is
learnt) it records the measured angle ``y``, the mean, the latent variance with and without
the input-noise term of the pose covariance, and the observation noise (the GP's noise plus
the contact-regime angle noise). It prints, pooled and in contact (``|y| > 1 deg``), the 1-
and 2-sigma coverage as run and with parts left out or scaled, the median standard deviation
of each part, and the RMS error. The runs are the ordinary ``ocgp experiment plan`` episodes
(no figures, no run directory); the script only listens to
:func:`ocgp.experiments.calibration.predict_before_learning`.

Run: ``.venv/bin/python scripts/coverage_parts.py --seeds 0-3 [--set KEY=VALUE ...]``, e.g.
with the README's 1 cm / 10 deg settings (``--preset 1cm``) or exact poses (``--preset 0``).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import numpy as np

PRESETS = {
    "0": ["gp.input_noise=true", "gp.angle_noise_deg=0.5"],
    "3mm": ["perception.pose_noise_m=0.003", "perception.yaw_noise_deg=3",
            "perception.tracker=static", "gp.input_noise=true", "gp.angle_noise_deg=0.5"],
    "1cm": ["perception.pose_noise_m=0.01", "perception.yaw_noise_deg=10",
            "perception.tracker=static", "perception.tracker_contact_geometry=true",
            "perception.tracker_confirm_steps=2", "gp.input_noise=true",
            "gp.angle_noise_deg=0.5"],
}
"""Settings (besides the scene and threshold) of the noise levels of docs/uncertainty.md."""


def _parts(model: Any, robot: np.ndarray, poses: np.ndarray, tips: np.ndarray,
           near: np.ndarray) -> list[tuple[float, ...]]:
    """``(y, mean, latent, latent without the input-noise term, observation noise, the GP's
    own noise)`` of the near objects of a composite model, before it learns the step (it
    changes no model)."""
    out: list[tuple[float, ...]] = []
    for i in np.flatnonzero(near):
        m = model.models[i]
        mu, latent = m.predict(robot[None], poses[i])
        kept, m.pose_cov = m.pose_cov, None
        try:
            _, plain = m.predict(robot[None], poses[i])
        finally:
            m.pose_cov = kept
        noise = float(m.observation_variance(mu, poses[i])[0])
        out.append((float(tips[i]), float(mu[0]), float(latent[0]), float(plain[0]), noise,
                    float(m.noise_variance)))
    return out


def record(seed: int, sets: list[str]) -> np.ndarray:
    """The parts ``(n, 6)`` of one episode's prequential observations."""
    import ocgp.experiments.plan.episode as planning
    from ocgp.experiments.plan.episode import PlanConfig, run_episode
    from ocgp.io.config import load_config
    from ocgp.models import MultiObjectModel

    rows: list[tuple[float, ...]] = []
    scored = planning.predict_before_learning

    def listen(model: Any, robot_pose: Any, object_poses: Any, tips: Any, near_radius: float,
               seen: Any = None) -> Any:
        result = scored(model, robot_pose, object_poses, tips, near_radius, seen=seen)
        if isinstance(model, MultiObjectModel):
            near = np.hypot(object_poses[:, 0] - robot_pose[0],
                            object_poses[:, 1] - robot_pose[1]) <= near_radius
            if seen is not None:
                near &= seen
            rows.extend(_parts(model, robot_pose, object_poses, tips, near))
        return result

    planning.predict_before_learning = listen
    try:
        cfg = load_config(PlanConfig, None, [*sets, f"seed={seed}", "figures=false"])
        run_episode(cfg, None, progress=False)
    finally:
        planning.predict_before_learning = scored
    return np.array(rows).reshape(-1, 6)


def report(parts: np.ndarray) -> None:
    """Print the coverage table of the pooled parts ``(n, 6)``."""
    y, mu, latent, plain, noise, base = parts.T
    err = np.abs(y - mu)
    contact = np.abs(y) > np.radians(1.0)
    deg = np.degrees
    print(f"observations {len(y)}, in contact {int(contact.sum())}")
    print("| variance | pooled 1 / 2 sigma | in contact 1 / 2 sigma |")
    print("|---|---|---|")
    for name, var in (("as run", latent + noise),
                      ("without the input-noise term", plain + noise),
                      ("without the angle noise", latent + base),
                      ("without both", plain + base),
                      ("latent x 0.5", 0.5 * latent + noise),
                      ("latent x 0.25", 0.25 * latent + noise),
                      ("latent x 0.1", 0.1 * latent + noise),
                      ("the GP's noise alone", base)):
        s = np.sqrt(var)
        print(f"| {name} | {np.mean(err <= s):.3f} / {np.mean(err <= 2 * s):.3f} | "
              f"{np.mean(err[contact] <= s[contact]):.3f} / "
              f"{np.mean(err[contact] <= 2 * s[contact]):.3f} |")
    c = contact
    print(f"in contact, median std (deg): all {deg(np.sqrt(np.median((latent + noise)[c]))):.2f}"
          f", latent {deg(np.sqrt(np.median(plain[c]))):.2f}, input-noise term "
          f"{deg(np.sqrt(np.median(np.maximum(latent - plain, 0)[c]))):.2f}, noise "
          f"{deg(np.sqrt(np.median(noise[c]))):.2f}; RMS error in contact "
          f"{deg(np.sqrt(np.mean(err[c] ** 2))):.2f}, pooled {deg(np.sqrt(np.mean(err ** 2))):.2f}")


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-3", help="contiguous range, e.g. 0-3")
    parser.add_argument("--scene", default="crowded")
    parser.add_argument("--threshold", type=float, default=7.0, help="deg")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="1cm")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sets = [f"scene={args.scene}", f"safe.threshold_deg={args.threshold}",
            *PRESETS[args.preset], *args.set]
    parts = np.concatenate([record(s, sets) for s in _seeds(args.seeds)])
    print(f"{args.scene}, {args.threshold:g} deg, seeds {args.seeds}, preset {args.preset}: "
          + " ".join(sets))
    report(parts)


if __name__ == "__main__":
    main()
