"""Locality in batched prediction equals the dense prediction to 1e-9, for the exact and the
bounded GP, and a kernel that does not decay has no cut-off (dense prediction)."""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from ocgp.gp import RBF, OnlineGP, SparseOnlineGP, local, online, sparse
from ocgp.gp.kernels import Constant, make_kernel

NOISE = math.radians(0.6) ** 2
SIGNAL = math.radians(17.0) ** 2


def dense_predict(gp, Q, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(online, "_LOCAL_MIN_QUERIES", 10**9)
        m.setattr(sparse, "_LOCAL_MIN_QUERIES", 10**9)
        m.setattr(sparse, "_LOCAL_MIN_SUPPORT", 10**9)
        return gp.predict(Q)


@settings(max_examples=12, deadline=None)
@given(st.integers(5, 250), st.sampled_from(["rbf", "matern32", "matern52"]),
       st.floats(0.01, 0.05), st.booleans(), st.integers(0, 2**31))
def test_local_prediction_equals_dense(n, name, lengthscale, bounded, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-0.1, 0.1, (n, 2))
    y = 0.3 * np.sin(X[:, 0] / lengthscale) + rng.normal(0, 0.01, n)
    kernel = make_kernel(name, lengthscale=lengthscale, variance=SIGNAL)
    gp = (SparseOnlineGP(kernel, NOISE, budget=max(2, n // 3)) if bounded
          else OnlineGP(kernel, NOISE))
    gp.add(X, y)
    Q = rng.uniform(-0.45, 0.45, (600, 2))  # most far, some near: both paths
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sparse, "_LOCAL_MIN_SUPPORT", 1)  # the local path at any support size
        mean, var = gp.predict(Q)
        ref_mean, ref_var = dense_predict(gp, Q, mp)
    np.testing.assert_allclose(mean, ref_mean, atol=1e-9, rtol=0)
    np.testing.assert_allclose(var, ref_var, atol=1e-9, rtol=0)


def test_far_queries_get_the_prior_and_the_radius_scales_with_the_lengthscale():
    tol = local.kernel_tolerance(RBF(0.02, SIGNAL), NOISE, 1000)
    r = local.cutoff_radius(RBF(0.02, SIGNAL), 2, tol)
    assert r is not None and 8 * 0.02 < r < 10 * 0.02  # about 8.5 lengthscales
    r_ard = local.cutoff_radius(RBF([0.02, 0.04], SIGNAL), 2, tol)
    assert r_ard is not None and r_ard == pytest.approx(2 * r, rel=0.1)
    gp = OnlineGP(RBF(0.02, SIGNAL), NOISE)
    gp.add(np.zeros((1, 2)), [0.2])
    mean, var = gp.predict(np.c_[np.linspace(0.3, 0.4, 300), np.zeros(300)])
    np.testing.assert_array_equal(mean, 0.0)
    np.testing.assert_array_equal(var, SIGNAL)


def test_a_kernel_that_does_not_decay_has_no_cutoff(monkeypatch, rng):
    kernel = RBF(0.02, SIGNAL) + Constant(0.01)
    assert local.cutoff_radius(kernel, 2, 1e-12) is None
    gp = OnlineGP(kernel, NOISE)
    X = rng.uniform(-0.1, 0.1, (30, 2))
    gp.add(X, np.sin(X[:, 0] * 30))
    Q = rng.uniform(-1, 1, (400, 2))
    for a, b in zip(gp.predict(Q), dense_predict(gp, Q, monkeypatch), strict=True):
        np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------- the kept cut-off radius
KERNEL_NAMES = ["rbf", "matern32", "matern52"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(KERNEL_NAMES), st.integers(1, 26), st.booleans(), st.booleans(),
       st.floats(-13.0, -1.0), st.integers(0, 2**31))
def test_the_kept_radius_equals_the_direct_search(name, d, ard, constant, log_tol, seed):
    """For any kernel (isotropic or ARD, with or without a constant part) and dimension, and
    tolerances between the probes and exactly on them (where ``>`` decides), the radius from
    the kept profile is the direct search's, bit for bit."""
    rng = np.random.default_rng(seed)
    ls = rng.uniform(0.005, 0.5, d) if ard else float(rng.uniform(0.005, 0.5))
    kernel = make_kernel(name, lengthscale=ls, variance=float(rng.uniform(0.01, 2.0)))
    if constant:
        kernel = kernel + Constant(float(rng.uniform(1e-3, 1e-1)))
    profile = local.decay_profile(kernel, d)
    assert np.all(np.diff(profile) <= 0)
    on_probes = profile[rng.integers(0, profile.size, 3)]
    for tol in [10.0**log_tol, *on_probes, 0.0, -1.0, 10.0 * kernel.variance]:
        direct = local.cutoff_radius(kernel, d, float(tol))
        assert local.cached_cutoff_radius(kernel, d, float(tol)) == direct
        assert local.radius_from_profile(profile, float(tol)) == direct


def test_the_profile_is_kept_per_kernel_and_follows_its_hyperparameters(monkeypatch):
    monkeypatch.setattr(local, "_profiles", OrderedDict())  # no profile from another test
    calls = []
    real = local.decay_profile
    monkeypatch.setattr(local, "decay_profile", lambda k, d: calls.append(d) or real(k, d))
    kernel = RBF(0.02, SIGNAL)
    radii = [local.cached_cutoff_radius(kernel, 22, local.kernel_tolerance(kernel, NOISE, n))
             for n in range(1, 400, 7)]
    assert len(calls) == 1  # one probe for every n
    assert radii == [local.cutoff_radius(kernel, 22, local.kernel_tolerance(kernel, NOISE, n))
                     for n in range(1, 400, 7)]
    kernel.theta = kernel.theta + np.log(2.0)  # longer lengthscale: a new profile
    tol = local.kernel_tolerance(kernel, NOISE, 50)
    assert local.cached_cutoff_radius(kernel, 22, tol) == local.cutoff_radius(kernel, 22, tol)
    assert len(calls) == 2
    matern = make_kernel("matern32", lengthscale=0.02 * 2.0, variance=SIGNAL * 2.0)
    assert matern.theta_key == kernel.theta_key  # same numbers, another kernel
    assert local.cached_cutoff_radius(matern, 22, tol) == local.cutoff_radius(matern, 22, tol)
    assert len(calls) == 3


class _Wider(RBF):
    """An RBF four times wider that keeps the RBF's kind: its saved description and theta
    are the RBF's, its values are not."""

    def _profile(self, r2):
        return super()._profile(r2 / 16.0)


def test_a_subclass_that_keeps_its_parents_kind_gets_its_own_profile(monkeypatch):
    monkeypatch.setattr(local, "_profiles", OrderedDict())
    plain, wider = RBF(0.02, SIGNAL), _Wider(0.02, SIGNAL)
    assert plain.to_dict().keys() == wider.to_dict().keys() and \
        plain.theta_key == wider.theta_key
    tol = local.kernel_tolerance(plain, NOISE, 100)
    assert local.cutoff_radius(wider, 22, tol) > local.cutoff_radius(plain, 22, tol)
    for kernel in (plain, wider, plain + wider, wider + plain):  # the parent probed first
        assert local.cached_cutoff_radius(kernel, 22, tol) == \
            local.cutoff_radius(kernel, 22, tol)


# ------------------------------------------------------------- the index equals a KD-tree
def tree_near(points, radius, X):
    """What the index answered before: a fresh KD-tree over all points."""
    dist, _ = cKDTree(points).query(X, k=1, distance_upper_bound=radius)
    return np.isfinite(dist)


def full_state_like(rng, n, m, d, varying):
    """Training inputs spread over arrangements near one another, and queries that share
    every coordinate but ``varying`` (as the full-state model's: the robot's x-y varies, the
    objects' do not), some arrangements equal to the queries'."""
    base = rng.uniform(-0.3, 0.3, d)
    P = base + rng.normal(0, 0.03, (n, d)) * (rng.uniform(0, 1, (n, 1)) < 0.7)
    P[:, :varying] = rng.uniform(-0.3, 0.3, (n, varying))
    X = np.broadcast_to(base, (m, d)).copy()
    X[:, :varying] = rng.uniform(-0.35, 0.35, (m, varying))
    return P, X


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 120), st.integers(1, 400), st.sampled_from([2, 5, 9, 12, 24]),
       st.integers(0, 3), st.floats(0.01, 0.3), st.integers(0, 2**31))
def test_near_equals_a_fresh_kd_tree_as_points_are_appended(n, m, d, varying, radius, seed):
    """On random data (full-state-like and unstructured, points appended in steps as a GP's
    are), every answer of ``near`` equals a fresh KD-tree's."""
    rng = np.random.default_rng(seed)
    P, X = full_state_like(rng, n, m, d, min(varying, d))
    if rng.uniform() < 0.3:
        X = rng.uniform(-0.35, 0.35, (m, d))  # nothing shared
    for stop in sorted({1, max(1, n // 3), n}):
        ref = tree_near(P[:stop], radius, X)
        np.testing.assert_array_equal(local.NeighbourIndex(P[:stop], radius).near(X), ref)
        with pytest.MonkeyPatch.context() as mp:  # the screen's tree, as for many points
            mp.setattr(local, "_PRODUCT_MAX", 0)
            np.testing.assert_array_equal(local.NeighbourIndex(P[:stop], radius).near(X), ref)


@pytest.mark.parametrize("product_max", [None, 0])
@pytest.mark.parametrize("d", [12, 24])
def test_queries_exactly_at_the_radius_are_left_to_the_tree(d, product_max, rng,
                                                             monkeypatch):
    """A radius equal to a query's distance to a point (as the tree computes it) and exact
    duplicates with radius 0 fall in the band the screen cannot decide: the tree answers
    those, so they too equal it; elsewhere no tree is built."""
    if product_max is not None:  # the screen's own tree (over the varying coordinates)
        monkeypatch.setattr(local, "_PRODUCT_MAX", product_max)
    P, X = full_state_like(rng, 60, 500, d, 2)
    index = local.NeighbourIndex(P, 0.1)
    assert np.any(index.near(X)) and not np.all(index.near(X))
    assert index._tree is None  # decided by the screen alone
    dist, _ = cKDTree(P).query(X[:1], k=1)
    for radius in [float(dist[0]), float(np.nextafter(dist[0], 0)),
                   float(np.nextafter(dist[0], 1))]:
        index = local.NeighbourIndex(P, radius)
        assert np.any(index._screen(X)[1])
        np.testing.assert_array_equal(index.near(X), tree_near(P, radius, X))
    dup = np.vstack([P, X[:3]])
    index = local.NeighbourIndex(dup, 0.0)
    np.testing.assert_array_equal(index.near(X), tree_near(dup, 0.0, X))


def test_overflowing_and_non_finite_queries_get_the_trees_answer():
    P = np.zeros((5, 10))
    X = np.zeros((3, 10))
    X[2, 3] = 1e200  # finite, but its square overflows: the tree decides
    np.testing.assert_array_equal(local.NeighbourIndex(P, 0.5).near(X),
                                  tree_near(P, 0.5, X))
    X[1, 0] = np.inf  # the tree refuses it, and so does the index
    with pytest.raises(ValueError, match="finite"):
        tree_near(P, 0.5, X)
    with pytest.raises(ValueError, match="finite"):
        local.NeighbourIndex(P, 0.5).near(X)


@settings(max_examples=10, deadline=None)
@given(st.integers(1, 150), st.integers(1, 300), st.sampled_from([2, 3, 12]),
       st.floats(0.02, 0.3), st.integers(0, 2**31))
def test_cells_equal_those_of_a_fresh_kd_tree(n, m, d, radius, seed):
    rng = np.random.default_rng(seed)
    P, X = rng.uniform(-0.3, 0.3, (n, d)), rng.uniform(-0.4, 0.4, (m, d))
    got = local.NeighbourIndex(P, radius).cells(X)
    # Against brute-force distances: each cell holds every point within the radius of any
    # of its queries, and only points within its reach (radius + the cell's half-width).
    for q, p in got:
        within = np.flatnonzero((cdist(X[q], P) <= radius).any(axis=0))
        assert set(within.tolist()) <= set(p.tolist())
        centre = 0.5 * (X[q].min(axis=0) + X[q].max(axis=0))
        reach = radius + np.max(np.linalg.norm(X[q] - centre, axis=1))
        assert np.all(np.linalg.norm(P[p] - centre, axis=1) <= reach * (1 + 1e-12))
        assert np.all(np.diff(q) > 0) and np.all(np.diff(p) > 0)
    covered = np.concatenate([q for q, _ in got]) if got else np.zeros(0, int)
    assert len(set(covered.tolist())) == covered.size  # each query in one cell
    near = (cdist(X, P) <= radius).any(axis=1)
    assert set(np.flatnonzero(near).tolist()) <= set(covered.tolist())


class _TreeIndex(local.NeighbourIndex):
    """The index as it was: a KD-tree built over all points and asked every query."""

    def near(self, X):
        return tree_near(self.points, self.radius, X)


def test_full_state_predictions_equal_the_kd_tree_and_direct_radius_bit_for_bit(
        monkeypatch, rng):
    """The exact GP on 24-D full-state-like inputs, points added one at a time and 600
    queries predicted after each: means and variances equal, bit for bit, those with a
    fresh KD-tree and the direct radius search at every n."""
    P, X = full_state_like(rng, 80, 600, 24, 2)
    X[:, :2] *= 2.0  # some queries beyond every point's cut-off
    y = 0.2 * np.sin(P[:, 0] / 0.05) * np.exp(-np.sum((P - P[0]) ** 2, axis=1))
    new, old = OnlineGP(RBF(0.02, SIGNAL), NOISE), OnlineGP(RBF(0.02, SIGNAL), NOISE)
    for i in range(P.shape[0]):
        new.add(P[i], y[i])
        old.add(P[i], y[i])
        got = new.predict(X)
        with monkeypatch.context() as mp:
            mp.setattr(online, "NeighbourIndex", _TreeIndex)
            mp.setattr(online, "cached_cutoff_radius", local.cutoff_radius)
            ref = old.predict(X)
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
    assert 0 < np.sum(new._neighbours().near(X)) < X.shape[0]  # both paths taken
