"""Shapes as plain data (a dict of numbers and lists): what a scene file, a saved run or the
robot-log schema stores, and how it is read back with one-line errors naming the field.

Forms (lengths in metres, angles in radians):

* ``{"kind": "cylinder", "radius": r, "height": h}``
* ``{"kind": "box", "half_extents": [hx, hy, hz]}``
* ``{"kind": "compound", "parts": [{"half_extents": [...], "offset": [x, y], "yaw": a}, ...]}``
* ``{"kind": "lshape", "length_x": .., "length_y": .., "width": .., "height": ..}`` and
  ``{"kind": "tshape", "bar_length": .., "stem_length": .., "width": .., "height": ..}``,
  read only: they build the compounds of :meth:`Compound.l_shape` / :meth:`Compound.t_shape`,
  which :func:`shape_to_dict` writes in the general ``compound`` form.

``shape_from_dict(shape_to_dict(s)) == s`` for every shape (tested).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.shapes import Box, Compound, Cylinder, Part, Shape

__all__ = ["shape_from_dict", "shape_to_dict"]

_FIELDS: dict[str, tuple[str, ...]] = {
    "cylinder": ("radius", "height"),
    "box": ("half_extents",),
    "compound": ("parts",),
    "lshape": ("length_x", "length_y", "width", "height"),
    "tshape": ("bar_length", "stem_length", "width", "height"),
}
_PART_FIELDS = ("half_extents", "offset", "yaw")
_T = TypeVar("_T")


def shape_to_dict(shape: Shape) -> dict[str, Any]:
    """``shape`` as plain data (see the module docstring)."""
    if isinstance(shape, Cylinder):
        return {"kind": "cylinder", "radius": shape.radius, "height": shape.height}
    if isinstance(shape, Box):
        return {"kind": "box", "half_extents": list(shape.half_extents)}
    if isinstance(shape, Compound):
        return {"kind": "compound", "parts": [
            {"half_extents": list(p.box.half_extents), "offset": list(p.offset), "yaw": p.yaw}
            for p in shape.parts]}
    raise InvalidInputError(f"shape must be a Cylinder, Box or Compound; got {describe(shape)}")


def _fields(data: object, name: str, allowed: tuple[str, ...], required: tuple[str, ...],
            ) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise InvalidInputError(f"{name} must be a table of fields; got {describe(data)}")
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        raise InvalidInputError(
            f"{name} has unknown field {unknown[0]!r}; expected {', '.join(allowed)}")
    missing = [k for k in required if k not in data]
    if missing:
        raise InvalidInputError(f"{name} is missing {missing[0]!r} (needs {', '.join(required)})")
    return data


def _named(name: str, make: Callable[[], _T]) -> _T:
    """``make()``, its error re-worded to name the field as ``name`` does."""
    try:
        return make()
    except InvalidInputError as exc:
        message = str(exc)
        for prefix in ("Cylinder.", "Box.", "Part.", "Compound.l_shape ", "Compound.t_shape ",
                       "Compound."):
            if message.startswith(prefix):
                message = message[len(prefix):]
                break
        raise InvalidInputError(f"{name}.{message}") from exc


def shape_from_dict(data: object, name: str = "shape") -> Shape:
    """The shape ``data`` describes; an :class:`InvalidInputError` of one line naming
    ``name`` and the field (``objects[2].shape.radius must be ...``) when it is wrong."""
    if not isinstance(data, Mapping) or "kind" not in data:
        raise InvalidInputError(
            f"{name} must be a table with a kind ({', '.join(_FIELDS)}); got {describe(data)}")
    kind = data["kind"]
    if kind not in _FIELDS:
        raise InvalidInputError(
            f"{name}.kind must be one of {', '.join(_FIELDS)}; got {describe(kind)}")
    fields = _FIELDS[kind]
    values = _fields(data, name, ("kind", *fields), fields)
    if kind == "cylinder":
        return _named(name, lambda: Cylinder(values["radius"], values["height"]))
    if kind == "box":
        return _named(name, lambda: Box(values["half_extents"]))
    if kind == "lshape":
        return _named(name, lambda: Compound.l_shape(*(values[k] for k in fields)))
    if kind == "tshape":
        return _named(name, lambda: Compound.t_shape(*(values[k] for k in fields)))
    parts_data = values["parts"]
    if not isinstance(parts_data, list | tuple) or not parts_data:
        raise InvalidInputError(
            f"{name}.parts must be a non-empty list of parts; got {describe(parts_data)}")
    parts = [_part_from_dict(item, f"{name}.parts[{k}]") for k, item in enumerate(parts_data)]
    return _named(name, lambda: Compound(parts))


def _part_from_dict(data: object, name: str) -> Part:
    fields = _fields(data, name, _PART_FIELDS, ("half_extents",))
    box = _named(name, lambda: Box(fields["half_extents"]))
    return _named(name, lambda: Part(box, fields.get("offset", (0.0, 0.0)),
                                     fields.get("yaw", 0.0)))
