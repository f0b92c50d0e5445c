"""The analytic pusher-slider against the known properties of the ellipsoidal limit surface
(Lynch, Maekawa and Tanie 1992): the sticking twist in closed form, the centre of rotation of a
frictionless push at ``c^2 / d`` opposite the contact, a push through the centre translating by
the stroke, mirror symmetry, and the parameters' effect."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box
from ocgp.geometry.pushes import PushGeometry
from ocgp.models.pusher_slider import PusherSliderModel, mean_radius, twist_from_push
from ocgp.planning.push_mpc import PushModel

HX, HY = 0.04, 0.03
G = PushGeometry(Box((HX, HY, 0.08)), 0.012)


def test_a_sticking_push_has_the_closed_form_twist() -> None:
    rng = np.random.default_rng(0)
    c = 0.027
    r = np.column_stack([np.full(20, -HX), rng.uniform(-HY, HY, 20)])
    n = np.tile([1.0, 0.0], (20, 1))
    v = np.column_stack([np.ones(20), rng.uniform(-0.2, 0.2, 20)])
    tw = twist_from_push(r, n, v, c, mu=10.0)  # friction high enough to stick
    rx, ry, c2 = r[:, 0], r[:, 1], c * c
    den = c2 + rx**2 + ry**2
    vx = ((c2 + rx**2) * v[:, 0] + rx * ry * v[:, 1]) / den
    vy = (rx * ry * v[:, 0] + (c2 + ry**2) * v[:, 1]) / den
    np.testing.assert_allclose(tw[:, 0], vx, rtol=1e-12)
    np.testing.assert_allclose(tw[:, 1], vy, rtol=1e-12)
    np.testing.assert_allclose(tw[:, 2], (rx * vy - ry * vx) / c2, rtol=1e-12)
    # the contact point follows the pusher
    np.testing.assert_allclose(tw[:, 0] - tw[:, 2] * ry, v[:, 0], atol=1e-12)
    np.testing.assert_allclose(tw[:, 1] + tw[:, 2] * rx, v[:, 1], atol=1e-12)


@pytest.mark.parametrize("b", [0.005, 0.01, 0.02])
def test_a_frictionless_push_turns_about_c2_over_d_opposite_the_contact(b) -> None:
    c = 0.027
    tw = twist_from_push(np.array([[-HX, b]]), np.array([[1.0, 0.0]]),
                         np.array([[1.0, 0.0]]), c, mu=0.0)[0]
    # the force is along the normal; velocity zero at the centre of rotation
    cor = np.array([-tw[1] / tw[2], tw[0] / tw[2]])
    np.testing.assert_allclose(cor, [0.0, -c * c / b], rtol=1e-12)
    # the contact's normal velocity keeps up with the pusher
    assert tw[0] - tw[2] * b == pytest.approx(1.0)


def test_a_pusher_moving_away_moves_nothing() -> None:
    tw = twist_from_push(np.array([[-HX, 0.0]]), np.array([[1.0, 0.0]]),
                         np.array([[-1.0, 0.3]]), 0.027, 0.5)
    np.testing.assert_array_equal(tw, 0.0)


def test_a_push_through_the_centre_translates_by_the_stroke() -> None:
    model = PusherSliderModel(G)
    for angle in (0.0, math.pi / 2, math.pi, -math.pi / 2):
        mean, var = model.predict_push([[angle, 0.0, 0.03]], np.zeros((1, 3)))
        np.testing.assert_allclose(mean[0], [0.03 * math.cos(angle), 0.03 * math.sin(angle),
                                             0.0], atol=2e-4)
        np.testing.assert_array_equal(var, 0.0)
    assert isinstance(model, PushModel)


def test_mirrored_pushes_mirror_the_motion() -> None:
    model = PusherSliderModel(G)
    mean, _ = model.predict_push([[0.0, 0.015, 0.03], [0.0, -0.015, 0.03]], np.zeros((2, 3)))
    np.testing.assert_allclose(mean[0] * [1, -1, -1], mean[1], atol=1e-12)
    assert mean[0, 2] < 0.0  # an offset on the line's left (+n) turns it clockwise


def test_more_pressure_radius_turns_less_and_less_friction_slides_more() -> None:
    push = [[0.0, 0.02, 0.03]]
    base = PusherSliderModel(G).predict_push(push, np.zeros((1, 3)))[0][0]
    wide = PusherSliderModel(G, pressure_scale=1.5).predict_push(push, np.zeros((1, 3)))[0][0]
    assert abs(wide[2]) < abs(base[2])
    slick = PusherSliderModel(G, contact_friction=0.1, friction_scale=0.5)
    angled = [[0.5, 0.0, 0.03]]  # an oblique push slides along the face with little friction
    a = slick.predict_push(angled, np.zeros((1, 3)))[0][0]
    b = PusherSliderModel(G, contact_friction=1.0).predict_push(angled, np.zeros((1, 3)))[0][0]
    assert abs(a[1]) < abs(b[1])


def test_the_uniform_pressure_radius_of_a_rectangle() -> None:
    # mean distance from the centre over an 8 x 6 cm rectangle (numerical integral)
    xs, ys = np.meshgrid(np.linspace(-HX, HX, 801), np.linspace(-HY, HY, 601))
    assert mean_radius(G) == pytest.approx(float(np.mean(np.hypot(xs, ys))), rel=2e-3)


def test_bad_parameters_are_one_line() -> None:
    with pytest.raises(InvalidInputError, match="friction_scale must be a positive number"):
        PusherSliderModel(G, friction_scale=0.0)
