"""The hand and the compliant wrist: how a hybrid command moves the hand, and the wrench the
wrist's 6-D spring-damper exerts on the held object. Engine-free (numpy only), SI units.

This mirrors apo's own simulator (``src/arm/sim.rs``):

* The hand holds the object at the object's frame origin through a spring of stiffness
  ``K = diag(k_t, k_t, k_t, k_r, k_r, k_r)``. Its offset is the hand's translation minus the
  object's and the rotation vector of ``R_hand * R_object^-1`` (both in world axes); the spring
  pushes the object by ``K * offset``, the torque about the object's origin.
* Once per control period the hand moves by a twist about the command's ``origin``: each
  velocity axis at its set-point, each force axis at the admittance law's rate
  ``gain * (F_set - push)``, capped, ``push`` being the spring's force (torque) along the axis
  at the start of the period.

Unlike apo's quasi-static simulator the object here has mass, so the wrist also damps: the
damping matrix makes every mode of the object on the wrist spring critically damped (times
``damping_ratio``), ``C = 2 zeta M^1/2 (M^-1/2 K M^-1/2)^1/2 M^1/2`` with ``M`` the object's
6x6 mass matrix about its origin. Damping acts on the velocity of the hand relative to the
object, so it is zero whenever the object follows the hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import spatial
from .arm import Command, Pose, Setpoint


@dataclass(frozen=True)
class WristSettings:
    """The wrist and the force-axis controller, SI units."""

    #: N/m.
    translational_stiffness: float = 2000.0
    #: N m/rad.
    rotational_stiffness: float = 2.0
    #: 1: every mode of the object on the wrist critically damped.
    damping_ratio: float = 1.0
    #: m/(N s): the admittance of force axes (apo: 50 mm/(N s)).
    force_gain: float = 0.05
    #: rad/(N m s): the admittance of torque axes (apo uses the same number, 50).
    torque_gain: float = 50.0
    #: m/s: the fastest a force axis moves the hand (apo: 20 mm/s).
    max_force_speed: float = 0.02
    #: rad/s: the fastest a torque axis turns the hand.
    max_torque_speed: float = 0.5


@dataclass(frozen=True)
class Twist:
    """The hand's motion for one period: velocity ``linear`` (m/s) of the hand's point at
    ``centre`` and angular velocity ``angular`` (rad/s) about an axis through ``centre``."""

    centre: np.ndarray
    linear: np.ndarray
    angular: np.ndarray

    def moved(self, hand: Pose, duration: float) -> Pose:
        """``hand`` after ``duration`` seconds of this twist: rotated about ``centre``, then
        translated (as apo's simulator composes it)."""
        if not self.angular.any():
            return Pose(hand.position + self.linear * duration, hand.rotation)
        turn = spatial.from_rotation_vector(self.angular * duration)
        position = spatial.to_matrix(turn) @ (hand.position - self.centre) + self.centre
        return Pose(position + self.linear * duration, spatial.multiply(turn, hand.rotation))

    def velocity_at(self, point: np.ndarray) -> np.ndarray:
        """m/s: the velocity of the hand's point at ``point``."""
        return self.linear + spatial.cross(self.angular, point - self.centre)


def offset(hand: Pose, held: Pose) -> np.ndarray:
    """The hand's offset from the object at the object's origin: (translation m, rotation
    vector rad), world axes, as one 6-vector."""
    translation = hand.position - held.position
    rotation = spatial.rotation_vector(spatial.multiply(hand.rotation, spatial.conjugate(held.rotation)))
    return np.concatenate([translation, rotation])


class Wrist:
    """The spring-damper between the hand and the held object, and the admittance law."""

    def __init__(self, settings: WristSettings, mass_matrix: np.ndarray):
        """``mass_matrix``: the object's 6x6 mass matrix about its origin in its own axes
        (see :func:`mass_matrix_about_origin`)."""
        self.settings = settings
        self.stiffness_diagonal = np.array([settings.translational_stiffness] * 3 + [settings.rotational_stiffness] * 3)
        self.stiffness = np.diag(self.stiffness_diagonal)
        root = _symmetric_power(mass_matrix, 0.5)
        inverse_root = _symmetric_power(mass_matrix, -0.5)
        modal = inverse_root @ self.stiffness @ inverse_root
        #: rad/s: the object's natural frequencies on the wrist spring.
        self.frequencies = np.sqrt(np.maximum(np.linalg.eigvalsh(modal), 0.0))
        #: The damping matrix in the object's own axes.
        self.damping_local = 2.0 * settings.damping_ratio * root @ _symmetric_power(modal, 0.5) @ root

    def damping(self, rotation: np.ndarray) -> np.ndarray:
        """The damping matrix in world axes for the object turned by ``rotation`` (3x3). The
        object turns by at most milliradians in a period, so one per period serves its steps."""
        both = np.zeros((6, 6))
        both[:3, :3] = rotation
        both[3:, 3:] = rotation
        return both @ self.damping_local @ both.T

    def wrench(self, hand: Pose, held: Pose, relative_velocity: np.ndarray, damping: np.ndarray) -> np.ndarray:
        """The wrist's wrench on the object ``(force N, torque N m about its origin)``, world
        axes; ``relative_velocity`` is the hand's twist at the object's origin minus the
        object's, ``(linear m/s, angular rad/s)``, ``damping`` the matrix of :meth:`damping`."""
        return self.stiffness_diagonal * offset(hand, held) + damping @ relative_velocity

    def twist(self, command: Command, hand: Pose, held: Pose) -> Twist:
        """The hand's twist for this period: velocity axes at their set-points, force axes at
        ``gain * (F_set - push)``, capped, with ``push`` the spring's force (torque) along the
        axis now."""
        spring = self.stiffness_diagonal * offset(hand, held)
        s = self.settings

        def rate(setpoint: Setpoint, axis: np.ndarray, push: np.ndarray, gain: float, cap: float) -> float:
            if setpoint.kind == "velocity":
                return setpoint.value
            return float(np.clip(gain * (setpoint.value - push @ axis), -cap, cap))

        linear = np.zeros(3)
        angular = np.zeros(3)
        for i in range(3):
            axis = command.linear_axes[:, i]
            linear += axis * rate(command.linear[i], axis, spring[:3], s.force_gain, s.max_force_speed)
            axis = command.angular_axes[:, i]
            angular += axis * rate(command.angular[i], axis, spring[3:], s.torque_gain, s.max_torque_speed)
        return Twist(np.asarray(command.origin, dtype=float), linear, angular)


def mass_matrix_about_origin(mass: float, centre: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """The 6x6 mass matrix of a rigid body about its frame origin, in its own axes, acting on
    ``(velocity of the origin, angular velocity)``: ``mass`` kg, ``centre`` the centre of mass
    (m) and ``inertia`` the 3x3 inertia tensor about it (kg m^2), both in the body's frame."""
    c = spatial.skew(centre)
    matrix = np.zeros((6, 6))
    matrix[:3, :3] = mass * np.eye(3)
    matrix[:3, 3:] = -mass * c
    matrix[3:, :3] = mass * c
    # The parallel-axis theorem: I_origin = I_centre - m [c]x [c]x.
    matrix[3:, 3:] = inertia - mass * c @ c
    return matrix


def _symmetric_power(matrix: np.ndarray, power: float) -> np.ndarray:
    values, vectors = np.linalg.eigh(matrix)
    return (vectors * values**power) @ vectors.T
