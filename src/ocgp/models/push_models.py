"""Learnt models of what a push does to the pushed object, for the push-to-pose task.

Each answers the question the push planner asks (:class:`ocgp.planning.push_mpc.PushModel`):
for pushes ``(m, 3)`` (``angle, offset, depth`` in the object's frame,
:mod:`ocgp.geometry.pushes`) made on objects at planar states ``(m, 3)`` (``x, y, yaw``,
world frame), the mean and latent variance of the displacement ``(m, 3)`` (``dx, dy, dyaw``
in the object's frame before the push, :func:`~ocgp.geometry.outcomes.displacement`).
Both learn from nothing, one push at a time (:meth:`observe_push`), each with one GP of three
outputs on one kernel and one shared factor (:mod:`ocgp.gp.outputs`):

* :class:`ObjectCentricPushModel`: the input is the push in the object's frame,
  ``[cos angle, sin angle, offset / s, depth / s]`` (``s = input_scale``, 3 cm): where and how
  the robot met the object. What one push taught holds wherever the object stands.
* :class:`FullStatePushModel`: the paper's baseline, the same GP on world-frame states: the
  stroke's start in the world, its world direction, its depth and the object's world pose
  ``[x, y, cos yaw, sin yaw]``. The same push made after the object moved is a new input.

Both add known-zero samples at depth 0 (a stroke that ends where it first touches moves
nothing; the object-centric model's known-zero boundary samples play the same part for the tip
angle): over a ring of angles and offsets, for the full-state model at the object's pose
whenever it has moved ``zero_refresh_m`` since the last set. The analytic baseline is
:class:`~ocgp.models.pusher_slider.PusherSliderModel`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError, describe
from ocgp.geometry.pushes import PushGeometry, check_pushes, to_world
from ocgp.gp import FitWarning, HyperPrior, LogNormal, OnlineGP, ParamPrior, make_kernel

__all__ = ["PushGPSettings", "FullStatePushModel", "ObjectCentricPushModel", "check_states"]

Float = NDArray[np.float64]
OUTPUTS = ("dx", "dy", "dyaw")


def check_states(states: ArrayLike, m: int | None = None, name: str = "states") -> Float:
    """Planar states ``(m, 3)`` (``x, y, yaw``) as finite float64 (``(3,)`` becomes one row)."""
    try:
        arr = np.asarray(states, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} is not numeric: {describe(states)}") from None
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != 3 or not np.all(np.isfinite(arr)) or (
            m is not None and arr.shape[0] != m):
        want = f"({m}, 3)" if m is not None else "(m, 3)"
        raise InvalidInputError(f"{name} has shape {arr.shape}; expected finite {want} as "
                                "[x (m), y (m), yaw (rad)]")
    return arr


@dataclass(frozen=True)
class PushGPSettings:
    """The push models' GP hyperparameters (fixed: no fitting inside an episode).

    Attributes:
        lengthscale: the RBF kernel's lengthscale in the scaled inputs (unitless).
        displacement_std: prior std (m) of ``dx`` and ``dy``.
        turn_std: prior std (rad) of ``dyaw``.
        noise_ratio: the observation noise std over each output's prior std.
        input_scale: the length (m) offsets, depths and (times 3) positions are divided by.
        zero_angles: angles of the known-zero ring (0: none).
        per_depth: learn the displacement per stroke of ``input_scale`` instead of the
            displacement: the target is ``y * input_scale / depth``, the depth leaves the input
            and a prediction is scaled back by ``depth / input_scale`` (mean) and its square
            (variance). Quasi-statically a short push moves the object in proportion to the
            pusher's travel past contact, so one push teaches every depth at its contact, and
            a stroke that ends where it touches moves nothing without a known-zero ring (none
            is added).
        fit_after: fit the kernel's hyperparameters (MAP, :meth:`prior`) after every push
            once the model has seen this many (0: never; fixed as above). The kernel is then
            ARD, one lengthscale per input, starting from ``lengthscale``: how fast a turn
            changes with the offset need not be how fast it changes with the angle.
        mean_gain: the GP's prior mean (0: zero): a push moves the object this fraction of
            its depth along its own direction, without turning it (:meth:`prior_mean`). A
            quasi-static push through the middle moves the object about as far as the
            pusher travels past contact; the GP learns what this object does beyond that
            from the episode's pushes alone, and before the first one a push towards the
            goal is predicted to move the object towards it.
    """

    lengthscale: float = 0.6
    displacement_std: float = 0.03
    turn_std: float = 0.3
    noise_ratio: float = 0.05
    input_scale: float = 0.03
    zero_angles: int = 16
    per_depth: bool = False
    fit_after: int = 0
    mean_gain: float = 0.0

    def __post_init__(self) -> None:
        for name in ("lengthscale", "displacement_std", "turn_std", "noise_ratio",
                     "input_scale"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} must be a positive number; got "
                                        f"{describe(value)}")
        if not isinstance(self.zero_angles, int) or self.zero_angles < 0:
            raise InvalidInputError(f"zero_angles must be an integer >= 0; got "
                                    f"{describe(self.zero_angles)}")
        if not isinstance(self.fit_after, int) or self.fit_after < 0:
            raise InvalidInputError(f"fit_after must be an integer >= 0; got "
                                    f"{describe(self.fit_after)}")
        if not (isinstance(self.mean_gain, int | float) and math.isfinite(self.mean_gain)
                and 0.0 <= self.mean_gain <= 2.0):
            raise InvalidInputError(f"mean_gain must be a number in [0, 2]; got "
                                    f"{describe(self.mean_gain)}")
        if not isinstance(self.per_depth, bool):
            raise InvalidInputError(f"per_depth must be true or false; got "
                                    f"{describe(self.per_depth)}")

    def prior_mean(self, pushes: Float) -> Float:
        """``(m, 3)`` the prior mean of the displacements of ``pushes (m, 3)``:
        ``mean_gain * depth * (cos angle, sin angle)`` and no turn."""
        g = self.mean_gain * pushes[:, 2]
        out: Float = np.column_stack([g * np.cos(pushes[:, 0]), g * np.sin(pushes[:, 0]),
                                      np.zeros(pushes.shape[0])])
        return out

    @property
    def output_std(self) -> Float:
        """Each output's prior std ``(3,)`` (m, m, rad)."""
        return np.array([self.displacement_std, self.displacement_std, self.turn_std])

    @property
    def noise_variance(self) -> Float:
        """Each output's observation noise variance ``(3,)`` (m^2, m^2, rad^2)."""
        out: Float = (self.noise_ratio * self.output_std) ** 2
        return out

    def make_gp(self, input_dim: int) -> OnlineGP:
        """A fresh zero-mean GP of three outputs: kernel variance 1 and output scales the
        outputs' prior variances, so that all share the noise-to-signal ratio (ARD
        lengthscales when it is fitted)."""
        ls: float | Float = (np.full(input_dim, self.lengthscale) if self.fit_after
                             else self.lengthscale)
        kernel = make_kernel("rbf", lengthscale=ls, variance=1.0)
        return OnlineGP(kernel, noise_variance=self.noise_ratio**2, input_dim=input_dim,
                        n_outputs=3, output_scale=self.output_std**2)


    def prior(self) -> HyperPrior:
        """The fit's prior, in the GP's reference units (kernel variance 1, noise the
        ``noise_ratio``): each lengthscale log-normal at ``lengthscale`` (sd 1, within
        0.1-10), the signal std at 1 (sd 0.5) and the noise std at ``noise_ratio`` (sd 1,
        from half of it): a few pushes move them only as far as they show."""
        return HyperPrior(
            lengthscale=ParamPrior(LogNormal(self.lengthscale, 1.0), (0.1, 10.0)),
            signal_std=ParamPrior(LogNormal(1.0, 0.5)),
            noise_std=ParamPrior(LogNormal(self.noise_ratio, 1.0),
                                 (0.5 * self.noise_ratio, math.inf)),
            name="push")


class _PushGP:
    """What both learnt models share: the GP, the zero ring and the observation count."""

    feature_dim = 0
    depth_column = 0  # which column of :meth:`features` is the stroke's depth

    def __init__(self, geometry: PushGeometry, settings: PushGPSettings | None = None) -> None:
        if not isinstance(geometry, PushGeometry):
            raise InvalidInputError(f"geometry must be a PushGeometry; got "
                                    f"{describe(geometry)}")
        self.geometry = geometry
        self.settings = PushGPSettings() if settings is None else settings
        self.gp = self.settings.make_gp(self.input_dim)
        self.n_pushes = 0
        self.predict_calls = 0
        self.fits = 0
        self.fit_warnings = 0

    @property
    def input_dim(self) -> int:
        """The GP's input dimension (:meth:`inputs`)."""
        return self.feature_dim - int(self.settings.per_depth)

    @property
    def noise_variance(self) -> Float:
        """Each output's observation noise variance ``(3,)``."""
        return self.settings.noise_variance

    def zero_pushes(self) -> Float:
        """``(k, 3)`` the known-zero pushes: depth 0 on a ring of angles, offsets at the
        middle and at +/- 60 % of the range (none with ``per_depth``: there a stroke of depth
        0 predicts no motion by construction)."""
        n = self.settings.zero_angles
        if n == 0 or self.settings.per_depth:
            return np.zeros((0, 3))
        angles = np.linspace(-math.pi, math.pi, n, endpoint=False)
        lo, hi = self.geometry.offset_range(angles)
        rows = [np.stack([angles, lo + f * (hi - lo), np.zeros(n)], axis=-1)
                for f in (0.2, 0.5, 0.8)]
        return np.concatenate(rows)

    def features(self, pushes: Float, states: Float) -> Float:
        raise NotImplementedError  # pragma: no cover - each model defines it

    def inputs(self, pushes: Float, states: Float) -> Float:
        """The GP's inputs ``(m, input_dim)``: :meth:`features`, without the depth's column
        with ``per_depth``."""
        x = self.features(pushes, states)
        if self.settings.per_depth:
            x = np.delete(x, self.depth_column, axis=1)
        return x

    def _depth_ratio(self, pushes: Float) -> Float:
        """``(m, 1)`` each push's depth over ``input_scale`` (ones without ``per_depth``)."""
        if not self.settings.per_depth:
            return np.ones((pushes.shape[0], 1))
        out: Float = pushes[:, 2:3] / self.settings.input_scale
        return out

    def _add_zeros(self, state: Float) -> None:
        zeros = self.zero_pushes()
        if zeros.shape[0]:
            self.gp.add(self.inputs(zeros, np.repeat(state, zeros.shape[0], axis=0)),
                        np.zeros((zeros.shape[0], 3)))

    def observe_push(self, push: ArrayLike, state: ArrayLike, moved: ArrayLike) -> None:
        """Learn that ``push (3,)`` on the object at ``state (3,)`` moved it by ``moved (3,)``
        (``dx, dy, dyaw`` in its frame before the push)."""
        p = check_pushes(push, "push")
        s = check_states(state, 1, "state")
        y = np.asarray(moved, dtype=np.float64).reshape(1, -1)
        if y.shape != (1, 3) or not np.all(np.isfinite(y)):
            raise InvalidInputError(f"moved must be 3 finite numbers [dx, dy, dyaw]; got "
                                    f"{describe(moved)}")
        ratio = self._depth_ratio(p)
        if not np.all(ratio > 0):
            raise InvalidInputError(f"push depth must be positive to learn per depth; got "
                                    f"{describe(float(p[0, 2]))}")
        self._before_observe(s)
        if self.settings.mean_gain:
            y = y - self.settings.prior_mean(p)
        self.gp.add(self.inputs(p, s), y / ratio)
        self.n_pushes += 1
        after = self.settings.fit_after
        if after and self.n_pushes >= after:
            self.fit()

    def fit(self) -> None:
        """Fit the GP's hyperparameters to what it holds (MAP under
        :meth:`PushGPSettings.prior`, from the current ones); the fit's warnings (a value at
        its support's edge) are counted in :attr:`fit_warnings`, not raised."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", FitWarning)
            self.gp.fit_hyperparameters(prior=self.settings.prior())
        self.fits += 1
        self.fit_warnings += sum(issubclass(w.category, FitWarning) for w in caught)

    def _before_observe(self, state: Float) -> None:
        """Hook: the full-state model refreshes its zero ring here."""

    def predict_push(self, pushes: ArrayLike, states: ArrayLike) -> tuple[Float, Float]:
        """Mean and latent variance ``(m, 3)`` of the displacements of ``pushes (m, 3)`` on
        objects at ``states (m, 3)``: one GP prediction for all of them."""
        p = check_pushes(pushes)
        s = check_states(states, p.shape[0])
        self.predict_calls += 1
        mean, var = self.gp.predict(self.inputs(p, s))
        mean, var = np.asarray(mean).reshape(-1, 3), np.asarray(var).reshape(-1, 3)
        if self.settings.per_depth:
            ratio = self._depth_ratio(p)
            mean, var = mean * ratio, var * ratio**2
        if self.settings.mean_gain:
            mean = mean + self.settings.prior_mean(p)
        return mean, var


class ObjectCentricPushModel(_PushGP):
    """The displacement GP on the push in the object's frame (module docstring).

    With ``symmetry``, the shape's rotation group (:attr:`Shape.symmetry
    <ocgp.geometry.Shape.symmetry>`: half turns for a rectangle, quarter turns for a square,
    every turn for a cylinder) reduces each push to its fundamental domain: a push at angle
    ``a`` is the push at ``a - theta`` on the object turned by ``theta`` (a group element,
    the nearest to ``a``; for a rectangle the one that brings ``a`` into ``(c - pi, c]``,
    ``c`` the angle of its diagonal, so that the pushes on one face, whose directions lie
    between two corners' angles, are never split; for a cylinder ``theta = a``), its
    ``(dx, dy)`` turned by ``-theta`` and its ``dyaw`` the same; a prediction is turned back
    by ``theta`` (variances as independent outputs'). What a push on one face taught then
    holds on its images.
    """

    feature_dim = 4
    depth_column = 3

    def __init__(self, geometry: PushGeometry, settings: PushGPSettings | None = None,
                 symmetry: bool = False) -> None:
        super().__init__(geometry, settings)
        if not isinstance(symmetry, bool):
            raise InvalidInputError(f"symmetry must be true or false; got {describe(symmetry)}")
        group = geometry.shape.symmetry
        self.symmetry = symmetry and group.kind != "none"
        self._order = group.order if self.symmetry else 1
        cut = group.cut if group.kind == "C2" else None
        self._cut_angle = None if cut is None else math.atan2(cut[1], cut[0])
        self._add_zeros(np.zeros((1, 3)))

    def turns(self, pushes: Float) -> Float:
        """``(m,)`` the group element ``theta`` (rad) each push is reduced by (zeros without
        symmetry)."""
        a = pushes[:, 0]
        if not self.symmetry:
            return np.zeros_like(a)
        if self._order is None:  # axial: every push is the push along x
            return np.array(a)
        step = 2.0 * math.pi / self._order
        if self._cut_angle is not None:  # C2 cut along a direction: into (cut - pi, cut]
            edge: Float = step * np.ceil((a - self._cut_angle) / step)
            return edge
        out: Float = step * np.round(a / step)
        return out

    def _add_zeros(self, state: Float) -> None:
        zeros = self.zero_pushes()
        if zeros.shape[0]:
            reduced = self._reduce(zeros)[0]
            self.gp.add(self.inputs(reduced, np.repeat(state, zeros.shape[0], axis=0)),
                        np.zeros((zeros.shape[0], 3)))

    def _reduce(self, pushes: Float) -> tuple[Float, Float]:
        theta = self.turns(pushes)
        reduced = pushes.copy()
        reduced[:, 0] = pushes[:, 0] - theta
        return reduced, theta

    def observe_push(self, push: ArrayLike, state: ArrayLike, moved: ArrayLike) -> None:
        """As :meth:`_PushGP.observe_push`, the push and its displacement reduced."""
        p = check_pushes(push, "push")
        y = np.asarray(moved, dtype=np.float64).reshape(-1)
        if self.symmetry and y.shape == (3,):
            p, theta = self._reduce(p)
            c, s = math.cos(-theta[0]), math.sin(-theta[0])
            y = np.array([c * y[0] - s * y[1], s * y[0] + c * y[1], y[2]])
        super().observe_push(p, state, y)

    def predict_push(self, pushes: ArrayLike, states: ArrayLike) -> tuple[Float, Float]:
        """As :meth:`_PushGP.predict_push`; with symmetry, made on the reduced pushes and
        turned back."""
        p = check_pushes(pushes)
        if not self.symmetry:
            return super().predict_push(p, states)
        reduced, theta = self._reduce(p)
        mean, var = super().predict_push(reduced, states)
        c, s = np.cos(theta), np.sin(theta)
        m_out, v_out = mean.copy(), var.copy()
        m_out[:, 0] = c * mean[:, 0] - s * mean[:, 1]
        m_out[:, 1] = s * mean[:, 0] + c * mean[:, 1]
        v_out[:, 0] = c**2 * var[:, 0] + s**2 * var[:, 1]
        v_out[:, 1] = s**2 * var[:, 0] + c**2 * var[:, 1]
        return m_out, v_out

    def features(self, pushes: Float, states: Float) -> Float:
        """``(m, 4)``: ``[cos angle, sin angle, offset / s, depth / s]``; the states are not
        read (the input is the object's own frame)."""
        s = self.settings.input_scale
        return np.stack([np.cos(pushes[:, 0]), np.sin(pushes[:, 0]), pushes[:, 1] / s,
                         pushes[:, 2] / s], axis=-1)


class FullStatePushModel(_PushGP):
    """The displacement GP on world-frame states (module docstring).

    Args:
        geometry: where pushes meet the object (for the stroke's world start).
        settings: the GP's hyperparameters.
        zero_refresh_m: a fresh known-zero ring at the object's pose once it has moved
            this far (m) from the last ring's.
    """

    feature_dim = 9
    depth_column = 4

    def __init__(self, geometry: PushGeometry, settings: PushGPSettings | None = None,
                 zero_refresh_m: float = 0.02) -> None:
        super().__init__(geometry, settings)
        self.zero_refresh_m = float(zero_refresh_m)
        self._zero_at: Float | None = None

    def features(self, pushes: Float, states: Float) -> Float:
        """``(m, 9)``: the stroke's world start ``/ 3s``, its world direction (cos, sin), its
        depth ``/ s`` and the object's ``x, y`` ``/ 3s``, ``cos yaw``, ``sin yaw``."""
        s = self.settings.input_scale
        start = to_world(states, self.geometry.stroke(pushes)[0])
        heading = pushes[:, 0] + states[:, 2]
        return np.column_stack([start / (3 * s), np.cos(heading), np.sin(heading),
                                pushes[:, 2] / s, states[:, :2] / (3 * s),
                                np.cos(states[:, 2]), np.sin(states[:, 2])])

    def initialise(self, state: ArrayLike) -> None:
        """The first known-zero ring, at the object's first observed ``state (3,)``."""
        self._before_observe(check_states(state, 1, "state"))

    def _before_observe(self, state: Float) -> None:
        if self._zero_at is None or float(np.hypot(*(state[0, :2] - self._zero_at[:2]))) \
                >= self.zero_refresh_m:
            self._zero_at = state[0].copy()
            self._add_zeros(state[:1])
