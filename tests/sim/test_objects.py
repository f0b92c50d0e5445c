"""ObjectSpec: declarative validation with one-line errors, presets, random draws."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import RANDOM_RANGES, ObjectSpec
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
    message = str(err.value)
    assert message.startswith(f"ObjectSpec.{field} ") and "\n" not in message
    if isinstance(value, float) and math.isfinite(value):
        assert repr(value) in message


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": -1.0}, "ObjectSpec.mass must be > 0; got -1.0"),
        ({"friction": -0.1}, "ObjectSpec.friction must be >= 0; got -0.1"),
        ({"x": float("inf")}, "ObjectSpec.x must be finite; got inf"),
        ({"yaw": "north"}, "ObjectSpec.yaw must be a real number; got 'north'"),
        ({"radius": True}, "ObjectSpec.radius must be a real number; got True"),
        ({"name": ""}, "ObjectSpec.name must be a non-empty string; got ''"),
        (
            {"com_height": 0.3},
            "ObjectSpec.com_height must lie inside the body, in (0, height=0.2); got 0.3",
        ),
    ],
)
def test_errors_read_as_one_line(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidInputError) as err:
        ObjectSpec(**kwargs)  # type: ignore[arg-type]
    assert str(err.value) == message


def test_positional_constructor_numpy_numbers_and_copies() -> None:
    with pytest.raises(InvalidInputError, match="ObjectSpec.com_height must be > 0"):
        ObjectSpec(0.03, 0.18, 0.25, np.int64(0))  # type: ignore[arg-type]
    spec = ObjectSpec(0.03, 0.18, np.float32(0.25), 0.05, np.float64(0.5))  # type: ignore[arg-type]
    assert type(spec.mass) is float and spec.mass == pytest.approx(0.25)
    assert pickle.loads(pickle.dumps(spec)) == spec and hash(spec) == hash(spec.replace())
    with pytest.raises(InvalidInputError, match="ObjectSpec.mass must be > 0"):
        spec.replace(mass=0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.mass = 1.0  # type: ignore[misc]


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
