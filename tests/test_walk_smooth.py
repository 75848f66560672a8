"""The smooth interpolation: shape-preserving, C1, and the support foot still flat."""

import numpy as np
import pytest

from biped.synthesis import skeleton
from biped.synthesis.kinematics import foot_points
from biped.synthesis.mood import mood_names
from biped.synthesis.walk import build_walk

IDX = skeleton.DOF_INDEX
N = 4096


@pytest.fixture(scope="module", params=[(m, p) for p in ("human", "op3") for m in mood_names()],
                ids=lambda c: f"{c[0]}-{c[1]}")
def pair(request):
    m, p = request.param
    return build_walk(m, p, interp="linear"), build_walk(m, p, interp="smooth")


def test_same_keyframes_no_new_extremum_every_segment_monotone(pair):
    lin, smo = pair
    k = np.arange(8) / 8
    assert np.allclose(smo.angles_at(k), lin.angles_at(k), atol=1e-12)
    a = smo.angles_at(np.arange(N + 1) / N % 1.0)
    for s in range(8):
        seg = a[s * N // 8:(s + 1) * N // 8 + 1]
        lo, hi = np.minimum(seg[0], seg[-1]), np.maximum(seg[0], seg[-1])
        assert np.all(seg >= lo - 1e-9) and np.all(seg <= hi + 1e-9), s
        d = np.diff(seg, axis=0) * np.sign(seg[-1] - seg[0])
        assert np.all(d >= -1e-9), s


def test_no_corners_at_the_keyframes(pair):
    lin, smo = pair
    eps = 1e-6
    for k in range(8):
        p = k / 8
        left = (smo.angles_at(np.array([p % 1.0])) - smo.angles_at(np.array([(p - eps) % 1.0]))) / eps
        right = (smo.angles_at(np.array([(p + eps) % 1.0])) - smo.angles_at(np.array([p % 1.0]))) / eps
        assert np.allclose(left, right, atol=1e-3 * max(1.0, np.abs(left).max()))


def test_support_foot_flat_and_toe_flat_between_the_keyframes(pair):
    _, smo = pair
    ph = np.arange(N) / N
    fp = foot_points(smo.angles_at(ph), None, smo.proportions)
    flat = (ph >= 0.125) & (ph <= 0.25)  # right foot flat from recoil to passing
    assert np.abs(fp[flat, 2, 2] - fp[flat, 3, 2]).max() < 1e-9  # heel and toe level
    a = smo.angles_at(ph)
    pitch = -a[:, IDX["right_thigh.x"]] + a[:, IDX["right_shin.x"]] - a[:, IDX["right_heel.x"]]
    assert np.abs(pitch[flat]).max() < 1e-9
    toe_flat = (ph >= 0.25) & (ph <= 0.5)  # toe on the ground from passing to extended
    assert np.abs((pitch - a[:, IDX["right_toe.x"]])[toe_flat]).max() < 1e-9
    f = smo.sample(ph * smo.period_s)
    assert np.abs(f.foot_points[:, :, 2].min(axis=1)).max() < 1e-9
