"""Rotations: unit quaternions in apo's order ``(qx, qy, qz, qw)`` (scalar last), rotation
vectors and matrices, with numpy only, so that the wrist and the controller do not depend on
the physics engine (a real arm's driver reuses them as they are).

MuJoCo orders quaternions ``(w, x, y, z)``; the conversion happens only in ``engine.py``.

These run several times per engine step on 3- and 4-vectors, where numpy's per-call cost
dominates: they compute on Python floats and build one array at the end.
"""

from __future__ import annotations

import math

import numpy as np

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
#: A quaternion's length may be off 1 by this much: more is refused, less normalised (apo's rule).
QUATERNION_TOLERANCE = 1e-3


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The quaternion product ``a * b`` (first ``b``, then ``a``)."""
    ax, ay, az, aw = a.tolist()
    bx, by, bz, bw = b.tolist()
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    """The inverse of a unit quaternion."""
    x, y, z, w = q.tolist()
    return np.array([-x, -y, -z, w])


def to_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion."""
    x, y, z, w = q.tolist()
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def from_rotation_vector(r: np.ndarray) -> np.ndarray:
    """The rotation by ``|r|`` radians about ``r``."""
    x, y, z = r.tolist()
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        # First order, normalised: exact to rounding at such angles.
        w = 1.0 - angle * angle / 8
        norm = math.sqrt(w * w + angle * angle / 4)
        return np.array([x / 2 / norm, y / 2 / norm, z / 2 / norm, w / norm])
    s = math.sin(angle / 2) / angle
    return np.array([x * s, y * s, z * s, math.cos(angle / 2)])


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, the angle in [0, pi]) of a unit quaternion: the
    shorter way round, whichever sign ``q`` has."""
    x, y, z, w = q.tolist()
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    sine = math.sqrt(x * x + y * y + z * z)
    if sine < 1e-12:
        return np.array([2 * x, 2 * y, 2 * z])
    scale = 2.0 * math.atan2(sine, w) / sine
    return np.array([x * scale, y * scale, z * scale])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def moment(arms: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """The sum of ``arm x force`` over the rows of two (n, 3) arrays."""
    a, f = arms.T, forces.T
    return np.array(
        [
            float(np.dot(a[1], f[2]) - np.dot(a[2], f[1])),
            float(np.dot(a[2], f[0]) - np.dot(a[0], f[2])),
            float(np.dot(a[0], f[1]) - np.dot(a[1], f[0])),
        ]
    )


def skew(v: np.ndarray) -> np.ndarray:
    """The matrix of ``x -> v x x``."""
    x, y, z = v.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def normalised_pose(pose: list[float], where: str, error: type[Exception]) -> tuple[float, ...]:
    """``[x, y, z, qx, qy, qz, qw]`` with its quaternion normalised; raises ``error`` when the
    quaternion's length is off 1 by more than :data:`QUATERNION_TOLERANCE`."""
    norm = math.sqrt(sum(q * q for q in pose[3:]))
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise error(f"{where}: the quaternion has length {norm:g}, not 1 (order: qx, qy, qz, qw)")
    return tuple(pose[:3]) + tuple(q / norm for q in pose[3:])
