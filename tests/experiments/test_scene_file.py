"""Scene files (``--scene-file``): the examples read and round-trip, a file scene draws the same
scene for the same seed and varies within its jitters, a built-in scene written as a file draws
the same objects, and every kind of bad file is one line naming the object, field and value."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ocgp
from ocgp.errors import InvalidInputError
from ocgp.experiments.scene.catalog import SCENE_FAMILIES, make_scene
from ocgp.experiments.scene.checks import TABLE_MARGIN
from ocgp.experiments.scene.file import PushTarget, SceneFile, SceneObject, Variation
from ocgp.experiments.scene.io import (
    file_from_scene,
    read_scene_file,
    scene_from_text,
    scene_to_toml,
)
from ocgp.geometry import Box, Compound, Cylinder

EXAMPLES = sorted((Path(ocgp.__file__).parent / "scenes").glob("*.toml"))

GOOD = """\
name = "two"
start = [-0.25, 0.0]

[workspace]
x_min = -0.30
x_max = 0.30
y_min = -0.20
y_max = 0.20

[goal]
x_min = 0.22

[[objects]]
name = "a"
shape = { kind = "box", half_extents = [0.03, 0.05, 0.09] }
mass = 0.5
friction = 0.9
com_height = 0.06
x = 0.0
y = -0.06
vary = { x = 0.005, yaw = 0.2, mass = 0.05 }

[[objects]]
name = "b"
shape = { kind = "cylinder", radius = 0.04, height = 0.2 }
mass = 0.3
friction = 0.15
com_height = 0.04
x = 0.0
y = 0.06
"""


def test_the_examples_read_round_trip_and_draw():
    assert len(EXAMPLES) >= 2
    for path in EXAMPLES:
        scene, text = read_scene_file(path)
        assert text == path.read_text(encoding="utf-8")
        assert scene_from_text(scene_to_toml(scene)) == scene  # write -> read -> equal
        drawn = scene.draw(3)
        assert drawn == scene.draw(3) and len(drawn.specs) == len(scene.objects)
        assert drawn.name == f"{scene.name}/3"


def test_a_seed_draws_within_the_jitters_and_fixed_fields_stay():
    scene = scene_from_text(GOOD)
    a, b = scene.objects
    draws = [scene.draw(seed).specs for seed in range(40)]
    xs = [d[0].x for d in draws]
    assert len(set(xs)) == 40 and max(abs(x - a.x) for x in xs) <= a.vary.x
    assert all(abs(d[0].yaw - a.yaw) <= a.vary.yaw for d in draws)
    assert all(abs(d[0].mass - a.mass) <= a.vary.mass for d in draws)
    assert all(d[0].y == a.y and d[0].friction == a.friction for d in draws)  # not varied
    assert all(d[1] == draws[0][1] for d in draws)  # b varies nothing: the same every seed
    assert isinstance(draws[0][0].shape, Box) and draws[0][1].shape is None  # a bottle


@pytest.mark.parametrize("family", ["paper", "random", "crowded", "clutter"])
def test_a_built_in_scene_written_as_a_file_draws_the_same_objects(family):
    drawn = make_scene(family, 4)
    as_file = scene_from_text(scene_to_toml(file_from_scene(drawn)))  # checked on the way in
    again = as_file.draw(0)
    assert again.specs == drawn.specs and again.kinds == drawn.kinds
    assert (again.workspace, again.start_xy, again.goal_x) == (
        drawn.workspace, drawn.start_xy, drawn.goal_x)


FAMILY_HASHES = {
    "paper": "1e31de2db9706253c8a3841734247c145d66026f1c27259b9f59b8866a975801",
    "random": "a421fa5bb770fef12c33b0e49ca258ce6bcac91cfe4b6855e1a36e398285c23f",
    "crowded": "e907e48a0c8b1e778dfe32a9f6d36aa3d57774246587fbc436e3d480cfdbdae8",
    "clutter": "81f2a393e2cd198298d882a97b749dce5c74d0715757e51d5321326efa5101b0",
}
"""sha256 of the reprs of seeds 0-9 of each family, recorded before the families moved behind
the registry: a family must keep giving exactly these scenes."""


@pytest.mark.parametrize("family", sorted(FAMILY_HASHES))
def test_the_built_in_families_give_the_scenes_they_gave(family):
    text = "\n".join(repr(SCENE_FAMILIES[family].draw(s)) for s in range(10))
    assert hashlib.sha256(text.encode()).hexdigest() == FAMILY_HASHES[family]


_length = st.floats(0.01, 0.05)


@st.composite
def scenes(draw):
    kinds = draw(st.lists(st.sampled_from(["cylinder", "box", "lshape", "tshape"]),
                          min_size=1, max_size=4))
    objects = []
    for i, kind in enumerate(kinds):
        height = draw(st.floats(0.08, 0.25))
        if kind == "cylinder":
            shape = Cylinder(draw(_length), height)
        elif kind == "box":
            shape = Box([draw(_length), draw(_length), height / 2])
        elif kind == "lshape":
            w = draw(st.floats(0.01, 0.03))
            shape = Compound.l_shape(w + draw(_length), w + draw(_length), w, height)
        else:
            w = draw(st.floats(0.01, 0.03))
            shape = Compound.t_shape(w + draw(_length), draw(_length), w, height)
        jitter = draw(st.floats(0.0, 0.004))
        objects.append(SceneObject(
            name=f"o{i}", shape=shape, mass=draw(st.floats(0.1, 1.0)),
            friction=draw(st.floats(0.2, 1.0)), com_height=height * draw(st.floats(0.2, 0.6)),
            x=0.0, y=0.2 * i, yaw=draw(st.floats(-math.pi, math.pi)),
            label=draw(st.sampled_from(["", "tipping"])),
            vary=Variation(x=jitter, yaw=draw(st.sampled_from([0.0, 0.5])),
                           mass=draw(st.floats(0.0, 0.05)))))
    push = None
    if draw(st.booleans()):  # the push task's table: an object and a goal in the workspace
        push = PushTarget(draw(st.sampled_from([o.name for o in objects])),
                          (draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.1, 0.2)),
                           draw(st.floats(-4.0, 4.0))))
    return SceneFile(draw(st.sampled_from(["s", "my-scene_2.v1"])), tuple(objects),
                     (-0.3, 0.3, -0.1, 0.2 * len(objects)), (-0.25, -0.05),
                     draw(st.floats(0.0, 0.3)), push)


@settings(max_examples=40, deadline=None)
@given(scenes())
def test_any_scene_round_trips(scene):
    assert scene_from_text(scene_to_toml(scene)) == scene


def _bad(replace_from: str, replace_to: str) -> str:
    assert replace_from in GOOD
    return GOOD.replace(replace_from, replace_to, 1)


BAD = [
    # (the file's text, fragments of the one line)
    (_bad("y = 0.06\n", "y = 0.03\n"),
     ["objects[1] ('b')", "overlaps objects[0] ('a')", "x = 0, y = 0.03"]),
    (_bad("y = -0.06\n", "y = -0.31\n"),
     ["objects[0] ('a')", "off the table", "y = -0.31", "y_min"]),
    (_bad("x = 0.0\ny = -0.06\n", "x = 0.397\ny = -0.06\n"),
     ["objects[0] ('a')", "off the table", "with its jitter"]),
    (_bad("mass = 0.3\n", "mas = 0.3\n"),
     ["objects[1] ('b').mas", "did you mean 'mass'"]),
    (_bad("mass = 0.3\n", 'mass = "heavy"\n'),
     ["objects[1] ('b').mass = 'heavy'", "not a finite number (kg)"]),
    (_bad("mass = 0.3\n", "mass = -0.3\n"),
     ["objects[1] ('b').mass = -0.3", "must be > 0 (kg)"]),
    (_bad("mass = 0.3\n", "mass = true\n"), ["objects[1] ('b').mass = True", "number"]),
    (_bad("com_height = 0.04\n", "com_height = 0.3\n"),
     ["objects[1] ('b').com_height = 0.3", "height 0.2"]),
    (_bad("com_height = 0.04\n", ""), ["objects[1] ('b')", "missing 'com_height'"]),
    (_bad("radius = 0.04", "radius = -0.04"), ["objects[1] ('b').shape.radius", "-0.04"]),
    (_bad('kind = "box"', 'kind = "sphere"'), ["objects[0] ('a').shape.kind", "'sphere'"]),
    (_bad("mass = 0.05 }", "mass = 0.6 }"),
     ["objects[0] ('a').vary.mass = 0.6", "below mass = 0.5"]),
    (_bad("yaw = 0.2,", "yw = 0.2,"), ["objects[0] ('a').vary.yw", "did you mean 'yaw'"]),
    (_bad("yaw = 0.2,", "yaw = -0.2,"), ["objects[0] ('a').vary.yaw = -0.2", ">= 0"]),
    (_bad("start = [-0.25, 0.0]", "start = [-0.5, 0.0]"),
     ["start = [-0.5, 0]", "outside the workspace"]),
    (_bad("start = [-0.25, 0.0]", "start = [0.0, 0.0]"),
     ["start = [0, 0]", "inside objects[0] ('a')"]),
    (_bad("start = [-0.25, 0.0]", 'start = "left"'), ["start = 'left'", "two finite numbers"]),
    (_bad("x_min = 0.22", "x_min = -0.28"), ["goal.x_min = -0.28", "beyond the start"]),
    (_bad("x_max = 0.30", "x_max = -0.40"), ["workspace.x_max = -0.4", "above x_min"]),
    (_bad('name = "two"', 'name = "two words"'), ["name = 'two words'", "letters"]),
    (_bad('name = "two"', 'nam = "two"'), ["nam is not a key", "did you mean 'name'"]),
    (_bad("[goal]\n", "[gaol]\n"), ["gaol is not a key", "did you mean 'goal'"]),
    ("name = 'x'\n[[objects]\n", ["not valid TOML"]),
    (GOOD + '[push]\nobject = "c"\ngoal = [0.1, 0.0, 0.5]\n',
     ["push.object = 'c'", "none of the file's objects ('a', 'b')"]),
    (GOOD + "[push]\ngoal = [0.1, 0.0]\n",
     ["push.goal = [0.1, 0.0]", "three finite numbers [x, y, yaw]"]),
    (GOOD + "[push]\ngoal = [0.5, 0.0, 0.0]\n",
     ["push.goal = [0.5, 0, 0]", "outside the workspace"]),
    (GOOD + "[push]\ngaol = [0.1, 0.0, 0.0]\n", ["push.gaol is not a key", "'goal'"]),
    (GOOD + '[push]\nobject = "a"\n', ["push is missing 'goal'"]),
    (GOOD.split("[[objects]]")[0], ["the file is missing 'objects'"]),
]


@pytest.mark.parametrize(("text", "fragments"), BAD)
def test_a_bad_scene_file_is_one_line_naming_object_field_and_value(text, fragments):
    with pytest.raises(InvalidInputError) as info:
        scene_from_text(text, "bad.toml")
    message = str(info.value)
    assert "\n" not in message and message.startswith("scene file bad.toml: ")
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_jitter_that_could_overlap_or_leave_the_table_is_refused():
    near = _bad("y = 0.06\n", "y = 0.04\n")  # apart at rest, not at every jitter
    scene_from_text(near.replace("vary = { x = 0.005, yaw = 0.2, mass = 0.05 }", ""))
    with pytest.raises(InvalidInputError, match="position jitters"):
        scene_from_text(near)
    edge = 0.20 + TABLE_MARGIN  # b's centre on the table's edge in y
    scene_from_text(_bad("y = 0.06\n", f"y = {edge}\n"))
    with pytest.raises(InvalidInputError, match="off the table"):
        scene_from_text(_bad("y = 0.06\n", f"y = {edge + 0.001}\n"))


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(InvalidInputError, match="scene file") as info:
        read_scene_file(tmp_path / "nothing.toml")
    assert "\n" not in str(info.value)
