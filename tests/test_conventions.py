"""simlie.conventions without the peers: what NumPy alone can check (the comparisons with
GTSAM and pypose themselves are tests/test_stack_converters.py, in make test-stacks)."""

from __future__ import annotations

import numpy as np
import pytest

import simlie
from simlie.conventions import from_gtsam, from_gtsam_tangent, to_gtsam, to_gtsam_tangent
from simlie.errors import ResultOverflowError


def test_gtsam_translation_overflow_names_the_element() -> None:
    ok = simlie.from_parts(translation=[1.0, 2, 3], scale=2.0)
    bad = simlie.from_parts(translation=[1e10, 0, 0], scale=1e-300)
    with pytest.raises(ResultOverflowError, match=r"element \(1,\): t / alpha overflows"):
        to_gtsam(np.stack([ok, bad]))


def test_gtsam_round_trip_keeps_a_power_of_two_scales_translation_exactly() -> None:
    # t / s and s t are exact for s = 2^-2; the block goes through the polar factor and
    # the recovered scale, each rounded (a few units of 2^-52 of its norm)
    a = simlie.from_parts(
        rotation_vector=[0.3, -0.2, 0.1], translation=[1e300, -3, 5e-300], scale=0.25
    )
    b = from_gtsam(*to_gtsam(a))
    assert np.array_equal(b[:3, 3], a[:3, 3])
    assert np.abs(b[:3, :3] - a[:3, :3]).max() <= 4 * 2.0**-52 * 0.25


def test_gtsam_tangent_permutation_is_its_own_inverse() -> None:
    xi = np.arange(14.0).reshape(2, 7)
    assert np.array_equal(to_gtsam_tangent(xi)[..., :3], xi[..., 3:6])
    assert np.array_equal(from_gtsam_tangent(to_gtsam_tangent(xi)), xi)
