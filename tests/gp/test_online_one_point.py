"""The one-point update (OnlineGP.add of one point, its kernel row by Kernel.column) gives the
GP the factor the kernel call gives, to the last bit, whatever mix of single adds, batch adds,
refused adds, growth and hyperparameter changes came before."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ocgp.errors import NumericalError
from ocgp.gp import RBF, OnlineGP
from ocgp.gp.kernels import Matern32, Matern52

steps = st.lists(st.sampled_from(["one", "one", "one", "batch", "refused", "theta"]),
                 min_size=1, max_size=40)


@settings(max_examples=25, deadline=None)
@given(steps, st.sampled_from([RBF, Matern32, Matern52]), st.integers(1, 10), st.booleans(),
       st.integers(0, 2**31))
def test_single_adds_give_the_kernel_calls_factor_to_the_last_bit(ops, cls, d, ard, seed):
    rng = np.random.default_rng(seed)
    ls = rng.uniform(0.3, 2.0, d) if ard else 0.7
    fast = OnlineGP(cls(ls, 1.3), noise_variance=1e-3)
    slow = OnlineGP(cls(ls, 1.3), noise_variance=1e-3)
    kernel = slow.kernel
    kernel.column = lambda X, x: kernel(X, x[None])[:, 0]  # what add did before
    for gp in (slow, fast):
        draw = np.random.default_rng(seed + 1)
        gp.add(draw.normal(size=(2, d)), draw.normal(size=2))
        for op in ops:
            x = draw.normal(size=d)
            if op == "one":
                gp.add(x, float(draw.normal()))
            elif op == "batch":
                gp.add(draw.normal(size=(3, d)), draw.normal(size=3))
            elif op == "refused":  # a point whose factor overflows: nothing changes
                with pytest.raises(NumericalError):
                    gp.add(gp.X[0] + 1e-9, 1e308)
            else:
                gp.kernel.theta = gp.kernel.theta + 0.05
    assert fast.n == slow.n
    np.testing.assert_array_equal(fast._factor.packed, slow._factor.packed)
    np.testing.assert_array_equal(fast._z[: fast.n], slow._z[: slow.n])


def test_a_refused_single_add_changes_nothing(rng):
    """After refused single adds (the factor would overflow), the points that follow at the
    same rows, in a batch or alone, give the GP of the data it holds."""
    gp = OnlineGP(RBF(0.5), noise_variance=1e-3)
    gp.add(rng.normal(size=(5, 2)), rng.normal(size=5))
    for following in (np.array([[0.1, 0.2], [0.3, 0.4]]), np.array([0.7, 0.8])):
        with pytest.raises(NumericalError):
            gp.add(gp.X[0] + 1e-9, 1e308)
        gp.add(following, np.full(following.size // 2, 0.5) if following.ndim == 2 else 0.5)
    gp.add(np.array([-0.7, 0.1]), 0.2)
    ref = OnlineGP(RBF(0.5), noise_variance=1e-3)
    ref.add(gp.X, gp.y)
    Q = rng.normal(size=(7, 2))
    for a, b in zip(gp.predict(Q), ref.predict(Q), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10, rtol=0)
    np.testing.assert_allclose(gp._factor.dense(), ref._factor.dense(), atol=1e-12)
