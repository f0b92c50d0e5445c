"""The Wilson interval against values computed from its definition, and its edges."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ocgp.errors import InvalidInputError
from ocgp.experiments.stats import wilson_interval

Z95 = 1.959963984540054


def _by_definition(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson interval is the set of q with (p - q)^2 <= z^2 q (1 - q) / n: the roots of
    (1 + z^2/n) q^2 - (2 p + z^2/n) q + p^2 = 0."""
    p = k / n
    roots = np.roots([1 + z * z / n, -(2 * p + z * z / n), p * p]).real
    return float(roots.min()), float(roots.max())


@pytest.mark.parametrize(("k", "n", "expected"), [
    (8, 10, (0.4901625, 0.9433178)),   # the textbook value (statsmodels' wilson method)
    (0, 10, (0.0, 0.2775328)),
    (10, 10, (0.7224672, 1.0)),
    (1, 20, (0.0088814, 0.2361312)),
])
def test_wilson_matches_reference_values(k: int, n: int, expected: tuple[float, float]) -> None:
    assert wilson_interval(k, n) == pytest.approx(expected, abs=5e-7)


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_is_the_definition_and_holds_the_estimate(kn: tuple[int, int]) -> None:
    k, n = kn
    low, high = wilson_interval(k, n)
    assert (low, high) == pytest.approx(_by_definition(k, n), abs=1e-9)
    assert 0.0 <= low <= k / n <= high <= 1.0


def test_edges_are_exact_and_the_interval_narrows_with_n() -> None:
    assert wilson_interval(0, 7)[0] == 0.0 and wilson_interval(7, 7)[1] == 1.0
    widths = [np.subtract(*wilson_interval(n // 2, n)[::-1]) for n in (10, 40, 160)]
    assert widths[0] > widths[1] > widths[2]
    # a wider confidence gives a wider interval
    lo90, hi90 = wilson_interval(5, 10, 0.90)
    lo95, hi95 = wilson_interval(5, 10)
    assert lo95 < lo90 and hi90 < hi95
    assert math.isclose(lo95 + hi95, 1.0)  # symmetric at p = 1/2


@pytest.mark.parametrize(("k", "n", "conf", "word"), [
    (0, 0, 0.95, "n=0"), (3, 2, 0.95, "successes=3"), (-1, 5, 0.95, "successes=-1"),
    (1, 5, 1.0, "confidence=1.0"), (1.5, 5, 0.95, "successes=1.5"),
])
def test_bad_input_is_named(k: int, n: int, conf: float, word: str) -> None:
    with pytest.raises(InvalidInputError, match=word):
        wilson_interval(k, n, conf)
