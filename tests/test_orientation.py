"""Orientation conversions: hand-computed values, round trips, spatialmath as an independent check."""

import numpy as np
import pytest

from beekin.exceptions import InvalidInputError
from beekin.orientation import (
    as_orientation, geodesic_angle, matrix_to_quat, matrix_to_rpy, quat_to_matrix, rotation_z_onto, rpy_to_matrix,
)

RZ90 = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])


def random_rotations(count, seed=0):
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(count, 4))
    return [quat_to_matrix(q / np.linalg.norm(q)) for q in quats]


def test_hand_computed_values():
    s = np.sqrt(0.5)
    np.testing.assert_allclose(quat_to_matrix([s, 0, 0, s]), RZ90, atol=1e-15)
    np.testing.assert_allclose(rpy_to_matrix([0, 0, np.pi / 2]), RZ90, atol=1e-15)
    np.testing.assert_allclose(rpy_to_matrix([np.pi / 2, 0, 0]), [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(matrix_to_quat(RZ90), [s, 0, 0, s], atol=1e-15)
    np.testing.assert_allclose(matrix_to_rpy(RZ90), [0, 0, np.pi / 2], atol=1e-15)
    assert geodesic_angle(np.eye(3), RZ90) == pytest.approx(np.pi / 2, abs=1e-15)
    assert geodesic_angle(np.eye(3), np.diag([1.0, -1, -1])) == pytest.approx(np.pi, abs=1e-15)


def test_round_trips_including_near_pi():
    rotations = random_rotations(200) + [np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    for r in rotations:
        np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(r)), r, atol=1e-14)
        np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(r)), r, atol=1e-14)
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(rpy_to_matrix([0.3, np.pi / 2, -0.2]))),
                               rpy_to_matrix([0.3, np.pi / 2, -0.2]), atol=1e-12)  # gimbal lock


def test_agrees_with_spatialmath():
    sm = pytest.importorskip("spatialmath")
    from spatialmath.base import rpy2r

    rng = np.random.default_rng(4)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        np.testing.assert_allclose(quat_to_matrix(q), sm.UnitQuaternion(q[0], q[1:]).R, atol=1e-14)
        rpy = rng.uniform(-3, 3, size=3)
        np.testing.assert_allclose(rpy_to_matrix(rpy), rpy2r(rpy, order="zyx"), atol=1e-14)


def test_rotation_z_onto_maps_z_onto_the_axis():
    for axis in ([0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0], [0.6, 0, 0.8], [1e-9, 0, -1], [1, 2, 3]):
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        r = rotation_z_onto(a)
        np.testing.assert_allclose(r @ [0, 0, 1], a, atol=1e-15)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)


def test_as_orientation_forms():
    s = np.sqrt(0.5)
    for value, form in ((RZ90, None), ([s, 0, 0, s], "quaternion"), ([0, 0, np.pi / 2], "rpy"), ([0, 0, np.pi / 2], "rotvec"), (RZ90.ravel(), "matrix")):
        np.testing.assert_allclose(as_orientation(value, form), RZ90, atol=1e-15)
    assert as_orientation(None) is None
    np.testing.assert_allclose(as_orientation([1.0000001, 0, 0, 0], "quaternion"), np.eye(3), atol=1e-15)  # normalised
    with pytest.raises(InvalidInputError, match="order must be stated"):  # four numbers alone: no order guessed
        as_orientation([s, 0, 0, s])


@pytest.mark.parametrize("value, form, match", [
    ([1, 1, 0, 0], "quaternion", r"norm 1.41421; a unit quaternion \(w, x, y, z\) needs norm 1"),
    ([0, 0, 0, 0], "quaternion", r"has norm 0"),
    (np.diag([1.0, 1, 2]), None, r"is not a rotation matrix: max \|R R\^T - I\| = 3"),
    (np.diag([1.0, 1, -1]), None, r"det R = -1"),
    ([0, np.nan, 0], "rpy", r"must be finite"),
    ([1, 2], None, r"orientation has shape \(2,\)"),
    ([1, 2, 3], "euler", r"unknown orientation form 'euler'"),
    ("up", None, r"must be a 3x3 rotation matrix, a quaternion"),
])
def test_bad_orientations_raise(value, form, match):
    with pytest.raises(InvalidInputError, match=match):
        as_orientation(value, form)
