"""biped.gait.lipm: the cart-table model solved exactly for a piecewise-linear ZMP."""

import math

import numpy as np
import pytest

from biped.gait.lipm import GRAVITY, end_state_map, periodic_lipm, solve_lipm


def walk_zmp(period, ds, d=0.05, stride=0.0):
    """A periodic ZMP reference like the planner's: left -> right sole in double support,
    held under the right sole, to the left sole, held; forward under each sole in turn."""
    h = ds / 2
    t = np.array([0.0, h, 0.5, 0.5 + h, 1.0]) * period
    half = stride / 2
    p = np.array([[-half, d], [0.0, -d], [0.0, -d], [half, d], [half, d]])
    return t, p


def zmp_of(lipm, t):
    x, _, a = lipm.com(t)
    return x - a / lipm.omega ** 2


@pytest.mark.parametrize("period,ds,stride", [(1.2, 0.2, 0.08), (0.6, 0.1, 0.04), (2.0, 0.4, 0.0)])
def test_the_com_makes_exactly_the_reference_zmp_and_is_periodic(period, ds, stride):
    w = math.sqrt(GRAVITY / 0.22)
    t, p = walk_zmp(period, ds, stride=stride)
    lipm = periodic_lipm(w, t, p)
    ts = np.linspace(0.0, period, 2001)
    assert np.abs(zmp_of(lipm, ts) - lipm.zmp(ts)).max() < 1e-12
    x, v, a = lipm.com(np.array([0.0, period]))
    assert x[1] - x[0] == pytest.approx([stride, 0.0], abs=1e-10)
    assert v[1] == pytest.approx(v[0], abs=1e-10)
    assert a[1] == pytest.approx(a[0], abs=1e-9)
    # continuous velocity across the knots (a central difference matches the formula)
    k = t[1:-1]
    e = 1e-7
    xl, xr = lipm.com(k - e)[0], lipm.com(k + e)[0]
    assert np.abs((xr - xl) / (2 * e) - lipm.com(k)[1]).max() < 1e-6


def test_sway_amplitude_follows_the_closed_form_without_double_support():
    """With the ZMP switching from -d to +d at each half period (no double support) the
    orbit is y = p + A cosh(w (t - Ts/2)), so |y| peaks at d (1 - 1/cosh(w Ts / 2))."""
    d = 0.05
    for period, z in ((0.6, 0.22), (1.2, 0.22), (2.0, 0.22), (1.2, 0.15), (1.2, 0.30)):
        w = math.sqrt(GRAVITY / z)
        eps = 1e-7 * period  # a near-step: the reference must be continuous
        t = np.array([0.0, eps, 0.5 * period, 0.5 * period + eps, period])
        p = np.array([-d, d, d, -d, -d])[:, None]
        lipm = periodic_lipm(w, t, p)
        ts = np.linspace(0.0, period, 20001)
        amp = np.abs(lipm.com(ts)[0]).max()
        assert amp == pytest.approx(d * (1 - 1 / math.cosh(w * period / 4)), rel=1e-5)


def test_sway_grows_with_the_period_and_shrinks_with_the_height():
    def amp(period, z, ds=0.2):
        t, p = walk_zmp(period, ds)
        lipm = periodic_lipm(math.sqrt(GRAVITY / z), t, p)
        return np.ptp(lipm.com(np.linspace(0, period, 4001))[0][:, 1]) / 2

    periods = [0.6, 0.8, 1.2, 1.6, 2.0]
    a = [amp(T, 0.22) for T in periods]
    assert all(x < y for x, y in zip(a, a[1:]))
    assert a[-1] < 0.05  # the COM never goes beyond the sole centres
    heights = [0.15, 0.22, 0.30]
    b = [amp(1.2, z) for z in heights]
    assert all(x > y for x, y in zip(b, b[1:]))
    # more double support, less sway
    assert amp(1.2, 0.22, 0.4) < amp(1.2, 0.22, 0.1)


def test_the_end_state_map_agrees_with_the_initial_value_solution():
    w = math.sqrt(GRAVITY / 0.2)
    rng = np.random.default_rng(2)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.05, 0.2, 9)])
    p = rng.normal(scale=0.03, size=(10, 2))
    s0 = rng.normal(scale=0.02, size=(2, 2))
    lipm = solve_lipm(w, t, p, s0[0], s0[1])
    phi, g = end_state_map(w, t)
    end = phi @ s0 + g @ p
    assert np.allclose(end, [lipm.x[-1], lipm.v[-1]], atol=1e-12, rtol=1e-12)


def test_knot_times_must_increase():
    with pytest.raises(ValueError):
        solve_lipm(7.0, np.array([0.0, 0.0, 1.0]), np.zeros((3, 1)), 0.0, 0.0)
