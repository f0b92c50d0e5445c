"""Shapes as plain data: a round trip through a dict (and JSON) gives the same shape, and a
wrong dict fails in one line naming the field."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings

from ocgp.errors import InvalidInputError
from ocgp.geometry import Compound, shape_from_dict, shape_to_dict
from shape_cases import shapes


@settings(max_examples=100, deadline=None)
@given(shapes())
def test_a_shape_round_trips_through_plain_data(shape) -> None:
    data = json.loads(json.dumps(shape_to_dict(shape)))
    again = shape_from_dict(data)
    assert again == shape and type(again) is type(shape)
    assert again.symmetry == shape.symmetry


def test_the_l_and_t_forms_build_the_constructors_compounds() -> None:
    ell = shape_from_dict({"kind": "lshape", "length_x": 0.2, "length_y": 0.15, "width": 0.05,
                           "height": 0.1})
    assert ell == Compound.l_shape(0.2, 0.15, 0.05, 0.1)
    tee = shape_from_dict({"kind": "tshape", "bar_length": 0.2, "stem_length": 0.1,
                           "width": 0.04, "height": 0.08})
    assert tee == Compound.t_shape(0.2, 0.1, 0.04, 0.08)
    assert shape_to_dict(tee)["kind"] == "compound"


@pytest.mark.parametrize(("data", "message"), [
    ({"kind": "cylinder", "radius": -1, "height": 0.2},
     "objects[2].shape.radius must be a finite number > 0 (m); got -1"),
    ({"kind": "cylinder", "radius": 0.04}, "objects[2].shape is missing 'height'"),
    ({"kind": "box", "half_extent": [0.1, 0.1, 0.1]},
     "objects[2].shape has unknown field 'half_extent'; expected kind, half_extents"),
    ({"kind": "box", "half_extents": [0.1, 0.1]}, "objects[2].shape.half_extents must be 3"),
    ({"kind": "sphere"}, "objects[2].shape.kind must be one of cylinder, box, compound, "
                         "lshape, tshape; got 'sphere'"),
    ({"kind": "lshape", "length_x": 0.2, "length_y": 0.1, "width": 0.3, "height": 0.1},
     "objects[2].shape.width must be below both lengths"),
    ({"kind": "compound", "parts": []}, "objects[2].shape.parts must be a non-empty list"),
    ({"kind": "compound", "parts": [{"half_extents": [0.1, 0.1, 0.1], "offset": [0, "a"]}]},
     "objects[2].shape.parts[0].offset must be 2 finite numbers"),
    ({"kind": "compound", "parts": [{"half_extents": [0.1, 0.1, 0.1]},
                                    {"half_extents": [0.1, 0.1, 0.1], "offset": [0.1, 0.0]}]},
     "objects[2].shape.parts overlap"),
    ({"kind": "compound", "parts": [{"half_extents": [0.1, 0.1, 0.1], "yaw": "x"}]},
     "objects[2].shape.parts[0].yaw must be a finite number (rad)"),
    ("box", "objects[2].shape must be a table with a kind"),
])
def test_a_wrong_dict_fails_in_one_line_naming_the_field(data, message) -> None:
    with pytest.raises(InvalidInputError) as err:
        shape_from_dict(data, "objects[2].shape")
    assert str(err.value).startswith(message) and "\n" not in str(err.value)
