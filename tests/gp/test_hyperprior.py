"""Priors on hyperparameters in their own units: densities, supports, MAP fitting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import stats

from ocgp.errors import InvalidInputError
from ocgp.gp import (
    RBF,
    Gamma,
    HyperPrior,
    InverseGamma,
    LogNormal,
    Matern32,
    OnlineGP,
    ParamPrior,
    fit_hyperparameters,
)
from ocgp.gp import fit as gp_fit
from ocgp.gp.hyperprior import theta_names

pytestmark = pytest.mark.filterwarnings("ignore::ocgp.gp.FitWarning")

DENSITIES = [
    (LogNormal(0.02, 0.7), stats.lognorm(0.7, scale=0.02)),
    (Gamma(3.0, 40.0), stats.gamma(3.0, scale=1 / 40.0)),
    (InverseGamma(4.0, 0.05), stats.invgamma(4.0, scale=0.05)),
]


@pytest.mark.parametrize(("density", "reference"), DENSITIES, ids=lambda d: type(d).__name__)
def test_log_density_is_scipys_in_log_space_and_its_gradient_finite_differences(density,
                                                                                reference):
    for x in (0.003, 0.02, 0.3):
        u = math.log(x)
        value, grad = density.log_density(u)
        assert value == pytest.approx(reference.logpdf(x) + u, rel=1e-10, abs=1e-10)
        eps = 1e-6
        numeric = (density.log_density(u + eps)[0] - density.log_density(u - eps)[0]) / (2 * eps)
        assert grad == pytest.approx(numeric, rel=1e-6, abs=1e-6)


def test_inverse_gamma_from_tails_puts_the_mass_below_and_above():
    prior = InverseGamma.from_tails(0.003, 0.5, mass=0.01)
    ref = stats.invgamma(prior.shape, scale=prior.scale)
    assert ref.cdf(0.003) == pytest.approx(0.01, rel=1e-6)
    assert ref.sf(0.5) == pytest.approx(0.01, rel=1e-6)


def test_theta_prior_gradient_matches_finite_differences():
    prior = HyperPrior.physical(resolution=0.003, signal_std=0.3, noise_std=0.01)
    tp = prior.for_kernel(RBF(lengthscale=[0.02, 0.03], variance=0.09))
    theta = np.log([0.05, 0.01, 0.04, 2e-4])
    value, grad = tp.log_density(theta)
    for j in range(theta.size):
        step = np.zeros(4)
        step[j] = 1e-6
        numeric = (tp.log_density(theta + step)[0] - tp.log_density(theta - step)[0]) / 2e-6
        assert grad[j] == pytest.approx(numeric, rel=1e-6, abs=1e-8)
    # theta = 2 log std for the stds: the density of theta is that of log std, halved.
    ln = LogNormal(0.01, 1.0)
    only_noise = HyperPrior(noise_std=ParamPrior(ln)).for_kernel(RBF())
    v, _ = only_noise.log_density(np.array([0.0, 0.0, 2 * math.log(0.02)]))
    assert v == pytest.approx(ln.log_density(math.log(0.02))[0] - math.log(2.0))


@pytest.mark.parametrize(("make", "match"), [
    (lambda: LogNormal(0.02, -1.0), r"LogNormal.sd=-1.0 must be a positive"),
    (lambda: Gamma(float("nan"), 1.0), r"Gamma.shape=nan"),
    (lambda: InverseGamma(1.0, "a"), r"InverseGamma.scale must be a positive number"),
    (lambda: HyperPrior(noise_std=ParamPrior(support=(0.2, 0.1))),
     r"prior.noise_std.support=\(0.2, 0.1\) must satisfy 0 <= low < high"),
    (lambda: HyperPrior(lengthscale=ParamPrior(density=3.0)),
     r"prior.lengthscale.density must be LogNormal"),
    (lambda: HyperPrior(signal_std=(1.0, 2.0)), r"prior.signal_std must be an ocgp.gp.ParamPrior"),
    (lambda: HyperPrior.physical(resolution=0.0, signal_std=1.0, noise_std=0.1),
     r"prior.resolution=0.0"),
    (lambda: InverseGamma.from_tails(0.5, 0.003), r"low < high"),
])
def test_a_malformed_prior_is_one_error_naming_the_field(make, match):
    with pytest.raises(InvalidInputError, match=match):
        make()


def test_a_support_that_misses_the_bounds_names_the_field_and_a_sum_refuses_lengthscales(rng):
    X = rng.uniform(-1, 1, (20, 2))
    y = np.sin(X[:, 0])
    kernel = RBF(lengthscale=0.5, lengthscale_bounds=(1e-2, 1.0))
    prior = HyperPrior(lengthscale=ParamPrior(support=(2.0, 5.0)))
    with pytest.raises(InvalidInputError, match=r"prior.lengthscale.support=\(2, 5\) does not "
                                                r"meet the GP's bounds \[0.01, 1\]"):
        fit_hyperparameters(kernel, X, y, 1e-2, (1e-6, 1.0), prior=prior)
    with pytest.raises(InvalidInputError, match="prior.lengthscale and prior.signal_std apply"):
        fit_hyperparameters(RBF() + Matern32(), X, y, 1e-2, (1e-6, 1.0), prior=prior)
    with pytest.raises(InvalidInputError, match="prior must be an ocgp.gp.HyperPrior"):
        fit_hyperparameters(kernel, X, y, 1e-2, (1e-6, 1.0), prior="physical")
    # A noise prior alone applies to any kernel.
    noise_only = HyperPrior(noise_std=ParamPrior(LogNormal(0.1, 0.5), (0.05, math.inf)))
    result = fit_hyperparameters(RBF() + Matern32(), X, y, 1e-2, (1e-6, 1.0), prior=noise_only)
    assert math.exp(result.theta[-1] / 2) >= 0.05


def test_theta_names():
    assert theta_names(RBF())[0] == ["signal_std", "lengthscale", "noise_std"]
    assert theta_names(RBF(lengthscale=[1.0, 2.0]))[0][1:3] == ["lengthscale[0]",
                                                                 "lengthscale[1]"]
    assert theta_names(RBF() * RBF())[0] == ["theta[0]", "theta[1]", "theta[2]", "theta[3]",
                                             "noise_std"]


def _reference_lml(kernel, X, resid, theta):
    """R&W Alg. 2.1 and Eq. 5.9 written out with the kernel's own gradient tensor."""
    k = kernel.clone_with_theta(theta[:-1])
    noise = math.exp(theta[-1])
    n = X.shape[0]
    Ky = k(X) + noise * np.eye(n)
    L = np.linalg.cholesky(Ky)
    alpha = np.linalg.solve(Ky, resid)
    value = -0.5 * resid @ alpha - np.sum(np.log(np.diag(L))) - 0.5 * n * math.log(2 * math.pi)
    outer = np.outer(alpha, alpha) - np.linalg.inv(Ky)
    grad = 0.5 * np.einsum("ij,jik->k", outer, k.gradient(X))
    return value, np.concatenate([grad, [0.5 * noise * np.trace(outer)]])


@pytest.mark.parametrize("kernel", [
    RBF(lengthscale=0.4, variance=1.5), RBF(lengthscale=[0.3, 0.7], variance=0.8),
    Matern32(lengthscale=0.5), Matern32(lengthscale=[0.5, 0.2], variance=2.0),
    RBF(lengthscale=0.3) + Matern32(lengthscale=0.9, variance=0.1),
], ids=["rbf", "rbf-ard", "matern32", "matern32-ard", "sum"])
def test_the_one_pass_gradient_is_the_textbook_one(kernel, rng):
    X = rng.uniform(-1, 1, (30, 2))
    resid = np.sin(2 * X[:, 0]) + 0.1 * rng.normal(size=30)
    theta = np.concatenate([kernel.theta, [math.log(0.01)]])
    value, grad = gp_fit.log_marginal_likelihood(kernel, X, resid, theta)
    ref_value, ref_grad = _reference_lml(kernel, X, resid, theta)
    assert value == pytest.approx(ref_value, rel=1e-10)
    np.testing.assert_allclose(grad, ref_grad, rtol=1e-8, atol=1e-9)


def test_map_moves_the_fit_towards_the_prior_and_maximises_the_posterior(rng):
    X = rng.uniform(-1, 1, (40, 1))
    y = np.sin(4 * X[:, 0]) + 0.05 * rng.normal(size=40)
    gp = OnlineGP(RBF(lengthscale=0.3), noise_variance=1e-2)
    gp.add(X, y)
    ml = gp.fit_hyperparameters(rng=0)
    prior = HyperPrior(lengthscale=ParamPrior(LogNormal(2.0, 0.1)))
    gp.set_theta(np.log([1.0, 0.3, 1e-2]))
    mapped = gp.fit_hyperparameters(rng=0, prior=prior)
    assert mapped.prior == "custom" and ml.prior is None and ml.log_prior == 0.0
    ml_ls, map_ls = math.exp(ml.theta[1]), math.exp(mapped.theta[1])
    assert ml_ls < map_ls < 2.0  # pulled towards the prior's 2.0, held back by the data
    tp = prior.for_kernel(gp.kernel)
    at_ml = gp.log_marginal_likelihood(ml.theta) + tp.log_density(ml.theta)[0]
    assert mapped.log_posterior >= at_ml - 1e-6
    assert mapped.log_marginal_likelihood == pytest.approx(gp.log_marginal_likelihood(),
                                                           rel=1e-9)


@st.composite
def fit_cases(draw):
    n = draw(st.integers(3, 25))
    seed = draw(st.integers(0, 2**16))
    ls_lo = draw(st.floats(1e-3, 1.0))
    ls_hi = ls_lo * draw(st.floats(1.0, 1e3))
    sup_lo = draw(st.floats(1e-4, 2.0))
    sup_hi = sup_lo * draw(st.floats(1.0001, 1e3))
    noise_lo = draw(st.floats(1e-4, 0.5))
    noise_hi = max(noise_lo * 1.0001, draw(st.floats(1e-3, 1.0)))
    density = draw(st.sampled_from([None, LogNormal(0.1, 1.0), Gamma(2.0, 10.0),
                                    InverseGamma(3.0, 0.1)]))
    restarts = draw(st.integers(0, 2))
    scale = draw(st.floats(1e-3, 1e2))
    return n, seed, (ls_lo, ls_hi), (sup_lo, sup_hi), (noise_lo, noise_hi), density, restarts, \
        scale


def _inside_bounds_of_the_kernel(value, lo, hi):
    return lo * (1 - 1e-12) <= value <= hi * (1 + 1e-12)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fit_cases())
def test_fitting_with_priors_never_leaves_the_declared_support(case):
    n, seed, ls_bounds, ls_support, noise_support, density, restarts, scale = case
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    y = scale * (np.sin(3 * X[:, 0]) + rng.normal(size=n) * rng.uniform(0, 1))
    ls0 = math.sqrt(ls_bounds[0] * ls_bounds[1])
    kernel = RBF(lengthscale=ls0, variance=1.0, lengthscale_bounds=ls_bounds,
                 variance_bounds=(1e-6, 1e4))
    gp = OnlineGP(kernel, noise_variance=1e-2, noise_variance_bounds=(1e-10, 10.0))
    gp.add(X, y)
    prior = HyperPrior(lengthscale=ParamPrior(density, ls_support),
                       signal_std=ParamPrior(LogNormal(scale, 1.0), (1e-3, 1e2)),
                       noise_std=ParamPrior(density, noise_support))
    overlap = (max(ls_bounds[0], ls_support[0]), min(ls_bounds[1], ls_support[1]))
    if overlap[0] > overlap[1]:
        with pytest.raises(InvalidInputError, match="prior.lengthscale.support"):
            gp.fit_hyperparameters(n_restarts=restarts, rng=seed, prior=prior)
        return
    gp.fit_hyperparameters(n_restarts=restarts, rng=seed, prior=prior)
    ls = float(gp.kernel.lengthscale[0])
    signal, noise = math.sqrt(gp.kernel.variance), math.sqrt(gp.noise_variance)
    # The declared supports hold exactly; the kernel's own bounds to its 1e-12 check.
    assert ls_support[0] <= ls <= ls_support[1]
    assert 1e-3 <= signal <= 1e2
    assert noise_support[0] <= noise <= noise_support[1]
    assert _inside_bounds_of_the_kernel(ls, *ls_bounds)
    assert _inside_bounds_of_the_kernel(gp.noise_variance, 1e-10, 10.0)
