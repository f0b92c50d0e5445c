"""ObjectSpec validation, presets and random draws; the MJCF built from them."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import RANDOM_RANGES, ObjectSpec, SceneConfig, Workspace, build_mjcf, build_model
from ocgp.sim.objects import random_objects


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("radius", -0.01, "radius"),
        ("height", 0.0, "height"),
        ("mass", -1.0, "mass"),
        ("com_height", 0.25, "com_height"),
        ("com_height", 0.0, "com_height"),
        ("friction", -0.1, "friction"),
        ("x", float("nan"), "x"),
        ("yaw", "north", "yaw"),
    ],
)
def test_invalid_fields_name_field_and_value(field: str, value: object, needle: str) -> None:
    with pytest.raises(InvalidInputError, match=needle) as err:
        ObjectSpec.tipping(**{field: value})
    if isinstance(value, float) and math.isfinite(value):
        assert repr(value) in str(err.value)


def test_unknown_override_is_named() -> None:
    with pytest.raises(InvalidInputError, match="colour"):
        ObjectSpec.pushing(colour="red")


def test_presets_behave_by_the_quasi_static_rule_at_default_height() -> None:
    tipping, pushing = ObjectSpec.tipping(), ObjectSpec.pushing()
    assert tipping.tips_at(0.12) and not pushing.tips_at(0.12)
    # A tipped preset bottle released below the default fall angle (30 deg) comes back.
    assert tipping.critical_angle > math.radians(30) and pushing.critical_angle > math.radians(30)
    assert tipping.com_height > pushing.com_height and tipping.friction > pushing.friction
    moved = ObjectSpec.tipping(x=0.1, y=-0.05, yaw=1.0)
    assert (moved.x, moved.y, moved.yaw) == (0.1, -0.05, 1.0)
    assert moved.mass == tipping.mass


def test_random_is_seeded_in_range_and_covers_both_behaviours() -> None:
    a = ObjectSpec.random(np.random.default_rng(3))
    b = ObjectSpec.random(np.random.default_rng(3))
    c = ObjectSpec.random(np.random.default_rng(4))
    assert a == b and a != c
    rng = np.random.default_rng(0)
    specs = [ObjectSpec.random(rng) for _ in range(300)]
    for key in ("radius", "height", "mass", "friction", "x", "y", "yaw"):
        lo, hi = RANDOM_RANGES[key]
        values = np.array([getattr(s, key) for s in specs])
        assert values.min() >= lo and values.max() <= hi, key
    fractions = np.array([s.com_height / s.height for s in specs])
    assert fractions.min() >= RANDOM_RANGES["com_fraction"][0]
    tips = np.array([s.tips_at(0.12) for s in specs])
    assert 0.2 < tips.mean() < 0.95  # both tipping and sliding bottles are drawn
    fixed = ObjectSpec.random(np.random.default_rng(3), x=0.2, y=0.1, yaw=0.5)
    assert (fixed.x, fixed.y, fixed.yaw) == (0.2, 0.1, 0.5)
    assert fixed.mass == a.mass  # placement overrides do not shift the physical draws


def test_random_rejects_a_seed_in_place_of_a_generator() -> None:
    with pytest.raises(InvalidInputError, match="Generator"):
        ObjectSpec.random(0)  # type: ignore[arg-type]


def test_random_objects_do_not_overlap() -> None:
    specs = random_objects(np.random.default_rng(1), 6)
    for i, a in enumerate(specs):
        for b in specs[:i]:
            assert math.hypot(a.x - b.x, a.y - b.y) >= a.radius + b.radius


def test_mjcf_sets_mass_and_com_through_the_inertial_element() -> None:
    spec = ObjectSpec.tipping(mass=0.7, com_height=0.05, x=0.1)
    model = build_model([spec, ObjectSpec.pushing(x=-0.1)])
    body = model.body("obj0")
    assert model.body_mass[body.id] == pytest.approx(0.7)
    assert model.body_ipos[body.id][2] == pytest.approx(0.05)
    geom = model.geom("obj0_geom")
    assert model.geom_friction[geom.id][0] == pytest.approx(spec.friction)
    assert model.geom_friction[model.geom("table").id][0] == 0.0  # so the bottle's value rules
    assert model.actuator_forcelimited.all()
    # The EE's slide joints are limited to the workspace.
    ws = SceneConfig().workspace
    assert tuple(model.jnt_range[model.joint("ee_x").id]) == (ws.x_min, ws.x_max)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.xpos[model.body("ee").id][2] == pytest.approx(SceneConfig().ee_height)
    assert "<inertial" in build_mjcf([spec])


def test_workspace_validation() -> None:
    with pytest.raises(InvalidInputError, match="x_min < x_max"):
        Workspace(0.3, -0.3, -0.2, 0.2)
    with pytest.raises(InvalidInputError, match="workspace"):
        Workspace.coerce((0.0, 1.0, 2.0))
    assert Workspace.coerce((-0.3, 0.3, -0.2, 0.2)).as_tuple() == (-0.3, 0.3, -0.2, 0.2)
