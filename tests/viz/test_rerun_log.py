"""An episode written as a rerun recording and read back: its entities, their row counts,
the bottles' geometry and colours, and the tip-angle series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from ocgp.errors import InvalidInputError, OcgpError  # noqa: E402
from ocgp.viz.episode import EpisodeTrace  # noqa: E402
from ocgp.viz.rerun_log import SceneSolids, log_episode, tip_colors  # noqa: E402

STEPS = 12


def trace(n: int = 3) -> EpisodeTrace:
    rows = STEPS + 1
    ee = np.stack([np.linspace(-0.25, 0.0, rows), np.zeros(rows)], axis=1)
    poses = np.zeros((rows, n, 7))
    poses[..., 1] = (np.arange(n) - 1) * 0.092
    poses[..., 6] = 1.0
    tips = np.zeros((rows, n))
    angle = np.linspace(0.0, 0.3, rows)  # bottle 1 tips about the y axis
    poses[:, 1, 4], poses[:, 1, 6] = np.sin(angle / 2), np.cos(angle / 2)
    tips[:, 1] = angle
    modes = np.array(["start"] + ["explore"] * 5 + ["exploit"] * (STEPS - 5))
    return EpisodeTrace(ee=ee, poses=poses, tips_true=tips, mode=modes, radii=np.full(n, 0.04),
                        kinds=["tipping", "pushing", "tipping"][:n],
                        workspace=(-0.3, 0.3, -0.21, 0.21), goal=(0.22, 0.3, -0.21, 0.21),
                        threshold_deg=10.0)


def read_back(path: Path) -> dict[str, list]:
    chunks: dict[str, list] = {}
    for chunk in RrdReader(str(path)).store().stream():
        chunks.setdefault(chunk.entity_path, []).append(chunk)
    return chunks


def rows(chunks: list, timeline: str = "step") -> int:
    return sum(c.num_rows for c in chunks if timeline in c.timeline_names)


def column(chunks: list, name: str) -> list:
    out: list = []
    for c in chunks:
        batch = c.to_record_batch()
        if name in batch.schema.names:
            out.extend(batch.column(name).to_pylist())
    return out


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    t = trace()
    tips_obs = t.tips_true + 0.01
    X, Y = np.meshgrid(np.linspace(-0.3, 0.3, 7), np.linspace(-0.2, 0.2, 5))
    arm = np.zeros((STEPS + 1, 4, 7))
    arm[..., 2] = np.arange(4) * 0.2
    arm[..., 6] = 1.0
    return log_episode(t, tmp_path_factory.mktemp("rr") / "episode.rrd",
                       SceneSolids(heights=np.array([0.2, 0.22, 0.18])), tips_obs=tips_obs,
                       maps=(X, Y, 0.1 * X, 0.02 + 0 * Y), arm_links=arm)


def test_every_entity_is_recorded_on_the_step_timeline(recording: Path) -> None:
    chunks = read_back(recording)
    for static in ("/world", "/world/table", "/world/workspace", "/world/goal",
                   "/maps/mean", "/maps/std"):
        assert static in chunks, static
    for per_step in ("/world/bottles", "/world/ee", "/world/ee_path", "/world/arm/links",
                     "/world/arm/chain", "/tips/threshold"):
        assert rows(chunks[per_step]) == STEPS + 1, per_step
    for i in range(3):
        assert rows(chunks[f"/tips/true/{i}"]) == STEPS + 1
        assert rows(chunks[f"/tips/observed/{i}"]) == STEPS + 1
    assert rows(chunks["/planner/mode"]) == 3  # start, explore, exploit: each change once
    assert not list(recording.parent.glob(".*.tmp"))


def test_tip_series_are_in_degrees_and_bottles_sit_on_their_bases(recording: Path) -> None:
    chunks = read_back(recording)
    series = [v[0] for v in column(chunks["/tips/true/1"], "Scalars:scalars")]
    np.testing.assert_allclose(series, np.degrees(np.linspace(0.0, 0.3, STEPS + 1)))
    assert {v[0] for v in column(chunks["/tips/threshold"], "Scalars:scalars")} == {10.0}
    centres = column(chunks["/world/bottles"], "Cylinders3D:centers")
    first, last = np.array(centres[0]), np.array(centres[-1])
    np.testing.assert_allclose(first[:, 2], [0.1, 0.11, 0.09])  # half the heights up
    # the tipped bottle's centre leans along +x by sin(angle) * height / 2
    np.testing.assert_allclose(last[1], [0.11 * np.sin(0.3), 0.0, 0.11 * np.cos(0.3)],
                               atol=1e-6)
    labels = column(chunks["/world/bottles"], "Cylinders3D:labels")
    assert labels[0] == ["0", "1", "2"]


def test_bottle_colours_follow_the_top_views_scale(recording: Path) -> None:
    colours = column(read_back(recording)["/world/bottles"], "Cylinders3D:colors")
    expected = tip_colors(np.array([0.0, 0.3, 0.0]), 10.0)
    packed = [(int(r) << 24) | (int(g) << 16) | (int(b) << 8) | 255 for r, g, b in expected]
    assert colours[-1] == packed
    assert tuple(tip_colors(np.array([0.0]), 10.0)[0]) != tuple(expected[1])


def test_bad_input_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    t = trace()
    with pytest.raises(InvalidInputError, match="heights"):
        log_episode(t, tmp_path / "a.rrd", SceneSolids(heights=np.ones(2)))
    with pytest.raises(InvalidInputError, match=r"\.rrd"):
        log_episode(t, tmp_path / "a.txt", SceneSolids(heights=np.ones(3)))
    with pytest.raises(InvalidInputError, match="arm_link_poses"):
        log_episode(t, tmp_path / "a.rrd", SceneSolids(heights=np.ones(3)),
                    arm_links=np.zeros((2, 3, 7)))
    assert list(tmp_path.iterdir()) == []


def test_missing_rerun_names_the_install_command(tmp_path: Path, monkeypatch) -> None:
    import builtins

    real = builtins.__import__

    def no_rerun(name, *args, **kwargs):
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError("No module named 'rerun'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rerun)
    with pytest.raises(OcgpError, match=r"pip install 'ocgp\[rerun\]'"):
        log_episode(trace(), tmp_path / "a.rrd", SceneSolids(heights=np.ones(3)))


def test_the_3d_preview_is_drawn_from_the_file(recording: Path) -> None:
    from ocgp.viz.rerun_log import plot_recording_3d

    fig = plot_recording_3d(recording, step=STEPS)
    ax = fig.axes[0]
    assert sorted(t.get_text() for t in ax.texts) == ["0", "1", "2"]
    assert f"step {STEPS}" in ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["EE path", "end effector"]


def test_the_3d_preview_carries_the_scale_of_the_bottles_colours(recording: Path) -> None:
    """Issue 21, item 12: the bottles were coloured by tip angle with no scale to read."""
    from ocgp.viz.rerun_log import plot_recording_3d

    fig = plot_recording_3d(recording, step=STEPS)
    axes = [*fig.axes, *fig.axes[0].child_axes]  # the bar is an inset of the 3-D view
    bars = [ax for ax in axes if "tip angle" in ax.get_ylabel()]
    assert len(bars) == 1 and bars[0].get_ylim() == (0.0, 10.0)


def test_boxes_and_compound_parts_are_recorded_as_boxes_beside_the_cylinders(
        tmp_path: Path) -> None:
    from scipy.spatial.transform import Rotation

    from ocgp.geometry import Box, Compound

    box, lshape = Box([0.05, 0.02, 0.08]), Compound.l_shape(0.12, 0.1, 0.04, 0.1)
    t = trace()
    yaw = np.array([0.4, 0.0, -0.9])
    quats = Rotation.from_euler("z", yaw[:, None]).as_quat()
    poses = t.poses.copy()
    poses[:, [0, 2], 3:7] = quats[[0, 2]]
    poses[:, 0, :2], poses[:, 2, :2] = (-0.1, 0.05), (0.1, -0.08)
    t = EpisodeTrace(ee=t.ee, poses=poses, tips_true=t.tips_true, mode=t.mode,
                     radii=np.array([box.circumradius, 0.04, lshape.circumradius]),
                     kinds=["box", "pushing", "lshape"], workspace=t.workspace, goal=t.goal,
                     threshold_deg=t.threshold_deg)
    path = log_episode(t, tmp_path / "shapes.rrd",
                       SceneSolids(heights=np.array([0.16, 0.22, 0.1]),
                                   shapes=[box, None, lshape]))
    chunks = read_back(path)
    assert rows(chunks["/world/shapes"]) == STEPS + 1
    assert column(chunks["/world/bottles"], "Cylinders3D:labels")[0] == ["1"]
    assert column(chunks["/world/bottles"], "Cylinders3D:radii")[0] == [pytest.approx(0.04)]
    assert column(chunks["/world/shapes"], "Boxes3D:labels")[0] == ["0", "2", "2"]
    half = np.array(column(chunks["/world/shapes"], "Boxes3D:half_sizes")[0])
    centres = np.array(column(chunks["/world/shapes"], "Boxes3D:centers")[0])
    recorded = np.array(column(chunks["/world/shapes"], "Boxes3D:quaternions")[0])
    expected_half = [box.half_extents] + [p.box.half_extents for p in lshape.parts]
    np.testing.assert_allclose(half, expected_half, rtol=1e-6)
    where = [(0, [0.0, 0.0, 0.08])] + [(2, [*p.offset, 0.05]) for p in lshape.parts]
    for k, (i, local) in enumerate(where):
        turn = Rotation.from_quat(quats[i])
        np.testing.assert_allclose(centres[k], [*poses[0, i, :2], 0.0] + turn.apply(local),
                                   atol=1e-6)
        np.testing.assert_allclose(np.abs(recorded[k] @ quats[i]), 1.0, atol=1e-6)
    # the box's corner, from the recorded centre, quaternion and half sizes, is the shape's
    corner = centres[0] + Rotation.from_quat(recorded[0]).apply(half[0] * [1, 1, 1])
    np.testing.assert_allclose(corner, [*poses[0, 0, :2], 0.0]
                               + Rotation.from_quat(quats[0]).apply([0.05, 0.02, 0.16]),
                               atol=1e-6)
    from matplotlib.collections import Collection

    from ocgp.viz.rerun_log import plot_recording_3d

    preview = plot_recording_3d(path)  # draws the boxes' faces from the file
    # table, goal, the cylinder, the end effector (a scatter), and the three boxes
    assert sum(isinstance(c, Collection) for c in preview.axes[0].collections) == 7
    with pytest.raises(InvalidInputError, match=r"shapes is .*expected 3 entries"):
        log_episode(t, tmp_path / "b.rrd", SceneSolids(heights=np.ones(3), shapes=[box]))
