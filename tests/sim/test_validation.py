"""The declarative checks' one-line errors, on a small description of their own."""

from __future__ import annotations

from typing import Annotated

import numpy as np
import pytest
from pydantic import Field
from pydantic.dataclasses import dataclass

from ocgp.errors import InvalidInputError
from ocgp.sim.validation import CONFIG, XY, Count, Real, bounded, validated


@validated
@dataclass(frozen=True, config=CONFIG)
class Probe:
    """A description with one field of each kind."""

    length: Annotated[Real, bounded("a length (m)", gt=0.0)] = 1.0
    share: Annotated[Real, Field(ge=0.0, le=1.0)] = 0.5
    count: Annotated[Count, Field(ge=1)] = 1
    point: XY = (0.0, 0.0)
    label: str = "p"


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((), {"length": 0}, "Probe.length must be > 0; got 0"),
        ((), {"share": 1.5}, "Probe.share must be <= 1; got 1.5"),
        ((), {"length": np.inf}, "Probe.length must be finite; got inf"),
        ((), {"count": 2.0}, "Probe.count must be an int; got 2.0"),
        ((), {"count": True}, "Probe.count must be an int; got True"),
        ((), {"point": [1.0]}, "Probe.point must have shape (2,) as (x, y), not (1,); got [1.0]"),
        ((), {"label": 3}, "Probe.label must be a string; got 3"),
        ((), {"size": 3}, "Probe has no field 'size'; expected some of"),
        ((1.0, 2.0), {}, "Probe.share must be <= 1; got 2.0"),
        ((1.0, 0.5, 1, (0, 0), "q", 6), {}, "Probe takes at most 5 positional arguments"),
    ],
)
def test_errors_are_one_line_and_name_field_and_value(
    args: tuple[object, ...], kwargs: dict[str, object], message: str
) -> None:
    with pytest.raises(InvalidInputError) as err:
        Probe(*args, **kwargs)  # type: ignore[arg-type]
    assert str(err.value).startswith(message) and "\n" not in str(err.value)
    assert err.value.__cause__ is None


def test_numpy_numbers_are_taken_as_python_ones() -> None:
    probe = Probe(length=np.float32(2.0), count=np.int64(3), point=np.array([1, 2]))
    assert (probe.length, probe.count, probe.point) == (2.0, 3, (1.0, 2.0))
    assert type(probe.length) is float and type(probe.count) is int
