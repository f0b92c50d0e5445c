"""Fitting a log with the bounded GP (``GPDefaults(kind="sparse")``): under its budget it is
the exact fit, beyond it every point is learnt on a bounded support, hyperparameters are
fitted on the first points while the GP still holds them, and the exact GP's size limits
do not apply."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.gp import SparseOnlineGP
from ocgp.gp import online as gp_online
from ocgp.models import GPDefaults
from ocgp.robotlog import RobotLog, fit_full_state, fit_model
from ocgp.robotlog.fit import check_fit_room


def raster_log(T: int = 160, seed: int = 0, rows: slice | None = None) -> RobotLog:
    """``T`` rows: the end effector rasters over +-6 cm around one still bottle at the
    origin; its tip angle is a bump of 0.3 rad at the centre plus 0.01 rad noise. ``rows``
    keeps only those rows (the same values: the noise is drawn for all ``T``)."""
    rng = np.random.default_rng(seed)
    k = np.arange(T)
    x = 0.06 * np.sin(k * 0.37)
    y = 0.06 * np.cos(k * 0.11)
    ee = pose_from_xy_yaw(x, y, 0.12)
    objects = np.tile(pose_from_xy_yaw(0.0, 0.0, 0.0, 0.3), (T, 1, 1))
    values = (0.3 * np.exp(-(x**2 + y**2) / 0.03**2) + rng.normal(0, 0.01, T))[:, None]
    keep = slice(None) if rows is None else rows
    return RobotLog(k[keep] * 0.1, ee[keep], objects[keep], values[keep], ["bottle1"],
                    object_radii=[0.04])


QUERIES = pose_from_xy_yaw(np.linspace(-0.07, 0.07, 41), 0.01, 0.12)


def _predict(model, log):
    pred = model.predict(QUERIES, log.object_poses[-1])
    return (pred.mean, pred.var) if hasattr(pred, "mean") else pred


@pytest.mark.parametrize("fit", [False, True])
def test_under_its_budget_the_bounded_fit_is_the_exact_one(fit: bool) -> None:
    log = raster_log()
    args = dict(interaction_radius=0.10, fit_hyperparameters=fit, rng=3)
    exact = fit_model(log, **args)
    sparse = fit_model(log, defaults=GPDefaults(kind="sparse", budget=500), **args)
    gp = sparse.models[0].gp
    assert isinstance(gp, SparseOnlineGP) and not gp.sparse and gp.budget == 500
    assert gp.n == exact.models[0].gp.n > 100
    np.testing.assert_allclose(gp.kernel.lengthscale, exact.models[0].gp.kernel.lengthscale)
    for a, b in zip(_predict(sparse, log), _predict(exact, log), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10)


def test_beyond_its_budget_every_point_is_learnt_on_a_bounded_support() -> None:
    log = raster_log(T=400)
    exact = fit_model(log, interaction_radius=None, boundary_spacing=None)
    sparse = fit_model(log, defaults=GPDefaults(kind="sparse", budget=60),
                       interaction_radius=None, boundary_spacing=None)
    gp = sparse.models[0].gp
    assert gp.sparse and gp.n == 399 and gp.n_support <= 60
    mean_sparse, var_sparse = _predict(sparse, log)
    mean_exact, _ = _predict(exact, log)
    # 60 support points of a 2 cm lengthscale carry the 0.27 rad bump where the data are
    # (|x| <= 5 cm): within 0.01 rad (the noise) of the exact GP's mean on all 399 points
    # (measured: 0.0073).
    inside = np.abs(QUERIES[:, 0]) <= 0.05
    assert np.max(np.abs(mean_sparse - mean_exact)[inside]) < 0.01
    assert np.max(mean_exact) > 0.25
    assert np.all(var_sparse > 0) and np.all(var_sparse <= gp.kernel.variance * (1 + 1e-9))


def test_hyperparameters_are_fitted_on_the_points_held_before_the_budget_fills() -> None:
    """Budget 50 without boundary samples: the fit sees the first 50 pairs, i.e. rows 0-50;
    an exact fit of those rows alone gives the same hyperparameters."""
    log = raster_log(T=300)
    kw = dict(interaction_radius=None, boundary_spacing=None, fit_hyperparameters=True, rng=5)
    sparse = fit_model(log, defaults=GPDefaults(kind="sparse", budget=50), **kw)
    first = fit_model(raster_log(T=300, rows=slice(0, 51)), **kw)
    a, b = sparse.models[0].gp, first.models[0].gp
    assert a.sparse and a.n == 299 and b.n == 50
    np.testing.assert_allclose(a.kernel.lengthscale, b.kernel.lengthscale, rtol=1e-12)
    np.testing.assert_allclose(a.noise_variance, b.noise_variance, rtol=1e-12)
    assert not np.isclose(a.kernel.lengthscale, 0.02)  # it was fitted

    fs = fit_full_state(log, defaults=GPDefaults(kind="sparse", budget=50),
                        fit_hyperparameters=True, rng=5)
    fs_first = fit_full_state(raster_log(T=300, rows=slice(0, 51)), fit_hyperparameters=True,
                              rng=5)
    assert fs.gp.sparse and fs.gp.n == 299
    np.testing.assert_allclose(fs.gp.kernel.lengthscale, fs_first.gp.kernel.lengthscale,
                               rtol=1e-12)


def test_the_exact_gps_size_limit_does_not_bind_the_bounded_one(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gp_online, "MAX_POINTS", 100)  # read at call time
    log = raster_log(T=300)
    with pytest.raises(InvalidInputError, match="over the limit of 100 points"):
        fit_model(log, interaction_radius=None, boundary_spacing=None)
    model = fit_model(log, defaults=GPDefaults(kind="sparse", budget=50),
                      interaction_radius=None, boundary_spacing=None)
    assert model.models[0].gp.n == 299


def test_a_budget_with_no_room_to_fit_is_refused_in_one_line() -> None:
    log = raster_log()
    with pytest.raises(InvalidInputError) as info:  # 63 boundary samples fill 70 - 7
        fit_model(log, defaults=GPDefaults(kind="sparse", budget=70), fit_hyperparameters=True)
    message = str(info.value)
    assert "\n" not in message and "gp.budget=70" in message and "gp.budget=73" in message
    check_fit_room(GPDefaults(kind="sparse", budget=73), 63)  # just enough
    check_fit_room(GPDefaults(kind="exact"), 10_000)  # the exact GP is fitted on all
    fit_model(log, defaults=GPDefaults(kind="sparse", budget=70))  # no fit: no room needed
