"""The hand's controller and the wrist, against the definitions of apo's simulator
(src/arm/sim.rs), and the rotation helpers."""

import math
import unittest

import numpy as np

from apo_mujoco import spatial
from apo_mujoco.arm import Command, Pose, Setpoint
from apo_mujoco.wrist import Wrist, WristSettings, mass_matrix_about_origin, offset

AT_REST = Pose(np.zeros(3), spatial.IDENTITY.copy())


def cube_wrist(settings=WristSettings()):
    # A 50 g, 20 mm cube whose origin is at its centre of mass.
    inertia = np.eye(3) * 0.05 * 0.02**2 / 6
    return Wrist(settings, mass_matrix_about_origin(0.05, np.zeros(3), inertia))


def hold(linear, angular, origin=(0.0, 0.0, 0.0), axes=np.eye(3)):
    return Command(np.array(origin), axes, tuple(linear), axes, tuple(angular))


V = lambda v: Setpoint("velocity", v)  # noqa: E731
F = lambda f: Setpoint("force", f)  # noqa: E731


class Spatial(unittest.TestCase):
    def test_rotation_vectors_round_trip_and_take_the_short_way(self):
        for r in ([0.3, -0.2, 0.1], [0.0, 0.0, 3.0], [1e-14, 0.0, 0.0]):
            q = spatial.from_rotation_vector(np.array(r))
            np.testing.assert_allclose(spatial.rotation_vector(q), r, atol=1e-12)
            np.testing.assert_allclose(spatial.rotation_vector(-q), r, atol=1e-12)

    def test_products_and_matrices_agree(self):
        a = spatial.from_rotation_vector(np.array([0.3, 0.1, -0.4]))
        b = spatial.from_rotation_vector(np.array([-0.2, 0.5, 0.2]))
        np.testing.assert_allclose(
            spatial.to_matrix(spatial.multiply(a, b)), spatial.to_matrix(a) @ spatial.to_matrix(b), atol=1e-12
        )
        np.testing.assert_allclose(spatial.multiply(a, spatial.conjugate(a)), spatial.IDENTITY, atol=1e-15)
        v = np.array([1.0, -2.0, 0.5])
        np.testing.assert_allclose(spatial.cross(v, a[:3]), np.cross(v, a[:3]), atol=1e-15)
        np.testing.assert_allclose(spatial.skew(v) @ a[:3], np.cross(v, a[:3]), atol=1e-15)


class Offset(unittest.TestCase):
    def test_the_offset_is_apos(self):
        # sim.rs: translation hand - object; rotation (R_hand R_object^-1) as a rotation vector.
        held = Pose(np.array([0.01, 0.0, 0.0]), spatial.from_rotation_vector(np.array([0.0, 0.0, 0.3])))
        hand = Pose(np.array([0.01, 0.002, 0.0]), spatial.from_rotation_vector(np.array([0.0, 0.0, 0.5])))
        np.testing.assert_allclose(offset(hand, held), [0.0, 0.002, 0.0, 0.0, 0.0, 0.2], atol=1e-15)


class Controller(unittest.TestCase):
    def test_velocity_axes_move_at_their_set_points_in_the_task_frame(self):
        axes = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # columns: y, -x, z
        twist = cube_wrist().twist(hold((V(0.01), V(0.0), V(-0.002)), (V(0.0), V(0.0), V(0.1)), axes=axes), AT_REST, AT_REST)
        np.testing.assert_allclose(twist.linear, [0.0, 0.01, -0.002])
        np.testing.assert_allclose(twist.angular, [0.0, 0.0, 0.1])

    def test_force_axes_follow_the_admittance_law_capped(self):
        # The hand 1 mm below the object: the spring pushes it down with 2 N.
        held = Pose(np.array([0.0, 0.0, 0.001]), spatial.IDENTITY.copy())
        wrist = cube_wrist()
        down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
        for target, expected in ((2.2, 0.05 * 0.2), (2.0, 0.0), (10.0, 0.02), (-10.0, -0.02)):
            with self.subTest(target=target):
                twist = wrist.twist(hold((V(0.0), V(0.0), F(target)), (V(0.0),) * 3, axes=down), AT_REST, held)
                # v = 50 mm/(N s) x (F - push) along the axis (here -z), at most 20 mm/s.
                np.testing.assert_allclose(twist.linear, [0.0, 0.0, -expected], atol=1e-15)

    def test_torque_axes_follow_the_admittance_law_capped(self):
        # The hand turned 0.05 rad about z from the object: the spring twists it by 0.1 N m.
        hand = Pose(np.zeros(3), spatial.from_rotation_vector(np.array([0.0, 0.0, 0.05])))
        wrist = cube_wrist()
        for target, expected in ((0.102, 50.0 * 0.002), (0.1, 0.0), (1.0, 0.5), (-1.0, -0.5)):
            with self.subTest(target=target):
                twist = wrist.twist(hold((V(0.0),) * 3, (V(0.0), V(0.0), F(target))), hand, AT_REST)
                # 50 rad/(N m s) x (T - push), at most 0.5 rad/s.
                np.testing.assert_allclose(twist.angular, [0.0, 0.0, expected], atol=1e-12)

    def test_a_turn_is_about_the_origin_and_moves_the_hand_point_there(self):
        twist = cube_wrist().twist(hold((V(0.0),) * 3, (V(0.0), V(0.0), V(math.pi / 2)), origin=(0.1, 0.0, 0.0)), AT_REST, AT_REST)
        moved = twist.moved(AT_REST, 1.0)
        np.testing.assert_allclose(moved.position, [0.1, -0.1, 0.0], atol=1e-15)
        np.testing.assert_allclose(spatial.rotation_vector(moved.rotation), [0.0, 0.0, math.pi / 2], atol=1e-15)
        np.testing.assert_allclose(twist.velocity_at(np.zeros(3)), [0.0, -0.1 * math.pi / 2, 0.0], atol=1e-15)


class Damping(unittest.TestCase):
    def test_a_point_like_mass_is_damped_critically_on_each_axis(self):
        wrist = cube_wrist()
        # Centre of mass at the origin: the modes are the axes, C = 2 sqrt(k m) and 2 sqrt(k I).
        inertia = 0.05 * 0.02**2 / 6
        expected = [2 * math.sqrt(2000.0 * 0.05)] * 3 + [2 * math.sqrt(2.0 * inertia)] * 3
        np.testing.assert_allclose(np.diag(wrist.damping_local), expected, rtol=1e-9)
        np.testing.assert_allclose(wrist.damping_local - np.diag(np.diag(wrist.damping_local)), 0.0, atol=1e-12)
        np.testing.assert_allclose(
            sorted(wrist.frequencies), sorted([200.0] * 3 + [math.sqrt(2.0 / inertia)] * 3), rtol=1e-9
        )

    def test_the_coupled_damping_is_critical_mode_by_mode(self):
        # An origin 10 mm below the centre of mass couples translation and rotation; in the mass
        # matrix's metric the damping is 2 zeta Omega, Omega the modal frequencies.
        inertia = np.eye(3) * 3.3e-6
        mass = mass_matrix_about_origin(0.05, np.array([0.0, 0.0, 0.01]), inertia)
        wrist = Wrist(WristSettings(damping_ratio=0.7), mass)
        values, vectors = np.linalg.eigh(mass)
        inverse_root = (vectors / np.sqrt(values)) @ vectors.T
        modal_damping = inverse_root @ wrist.damping_local @ inverse_root
        modal_stiffness = inverse_root @ wrist.stiffness @ inverse_root
        np.testing.assert_allclose(modal_damping @ modal_damping, (2 * 0.7) ** 2 * modal_stiffness, rtol=1e-8, atol=1e-6)

    def test_the_damping_turns_with_the_object(self):
        mass = mass_matrix_about_origin(0.05, np.array([0.0, 0.0, 0.01]), np.eye(3) * 3.3e-6)
        wrist = Wrist(WristSettings(), mass)
        rotation = spatial.to_matrix(spatial.from_rotation_vector(np.array([0.2, -0.4, 0.3])))
        world = wrist.damping(rotation)
        local_velocity = np.array([0.01, -0.02, 0.0, 0.1, 0.0, -0.2])
        world_velocity = np.concatenate([rotation @ local_velocity[:3], rotation @ local_velocity[3:]])
        local_force = wrist.damping_local @ local_velocity
        np.testing.assert_allclose(
            world @ world_velocity, np.concatenate([rotation @ local_force[:3], rotation @ local_force[3:]]), atol=1e-12
        )


if __name__ == "__main__":
    unittest.main()
