"""The simulated arm's physics: free motion, pressing, friction, penetration, start checks.

Tolerances are stated where they are used, with why. Durations are as short as the physics
allows: a force axis settles with the time constant 1 / (k * gain) = 1 / (2 N/mm * 50 mm/(N s))
= 10 ms once in contact, but moves at most 20 mm/s to get there.
"""

import math
import unittest

import numpy as np

import support
import worlds
from apo_mujoco import spatial
from apo_mujoco.arm import ArmFault, Pose
from apo_mujoco.model import PhysicsSettings, penetration_bound
from support import MM, command, force, position_mm, run, started_arm, turning, velocity

#: mm: penetration the default contacts allow under a 30 N push (the welcome's accuracy).
BOUND = penetration_bound(PhysicsSettings()) / MM


def wrench_of_spring(arm):
    """What apo's simulator measures: minus the spring's wrench, -K (hand - object)."""
    from apo_mujoco.wrist import offset

    return -arm.wrist.stiffness_diagonal * offset(arm.hand, arm.held_pose())


class FreeMotion(unittest.TestCase):
    def test_the_object_follows_the_hand(self):
        arm = started_arm(worlds.box_on_table(height=50.0))
        last = run(arm, command(linear=(velocity(10.0), velocity(20.0), velocity(0.0))), 1000)[-1]
        # Damping acts on the hand's velocity relative to the object, so a steady motion has
        # no lag: after 1 s the object is where the hand is, to rounding.
        np.testing.assert_allclose(position_mm(last), [10.0, 20.0, 50.0], atol=1e-6)
        np.testing.assert_allclose(arm.hand.position / MM, [10.0, 20.0, 50.0], atol=1e-9)
        np.testing.assert_array_equal(last.wrench, np.zeros(6))
        self.assertEqual(last.contacts, 0)
        self.assertAlmostEqual(last.time, 1.0, places=12)

    def test_a_turn_is_about_the_commanded_origin(self):
        arm = started_arm(worlds.box_on_table(height=50.0))
        # 0.5 rad/s about the vertical axis through (30, 0, 50) mm, for 1 s: the object's
        # origin (at (0, 0, 50)) swings round that axis by 0.5 rad and turns by 0.5 rad.
        last = run(arm, command(angular=(turning(0.0), turning(0.0), turning(0.5)), origin=(30.0, 0.0, 50.0)), 1000)[-1]
        expected = [30.0 - 30.0 * math.cos(0.5), -30.0 * math.sin(0.5), 50.0]
        # The object trails the turning hand by the wrist's dynamic lag (its spring must
        # supply the centripetal force, tiny here): within a micrometre.
        np.testing.assert_allclose(position_mm(last), expected, atol=1e-3)
        angle = np.linalg.norm(spatial.rotation_vector(last.pose.rotation))
        self.assertAlmostEqual(angle, 0.5, delta=1e-4)
        np.testing.assert_allclose(arm.hand.position / MM, expected, atol=1e-9)


class Pressing(unittest.TestCase):
    def test_pressing_onto_a_table_with_5_n_measures_5_n_up_and_stops_at_the_table(self):
        arm = started_arm(worlds.box_on_table(height=2.0))
        last = run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-5.0))), 1000)[-1]
        # At rest the contact force balances the spring exactly but for the admittance's
        # residual (e^-90 after 0.9 s in contact) and the solver's tolerance: 1 mN is ample.
        np.testing.assert_allclose(last.wrench[:3], [0.0, 0.0, 5.0], atol=1e-3)
        np.testing.assert_allclose(last.wrench[3:], 0.0, atol=1e-6)
        z = position_mm(last)[2]
        self.assertLessEqual(z, 0.0)
        self.assertGreater(z, -BOUND, "rests on the table, at most the contacts' penetration deep")
        # The hand went on below the box to load the spring: 5 N / 2 N/mm = 2.5 mm.
        self.assertAlmostEqual(arm.hand.position[2] / MM, z - 2.5, delta=1e-3)
        self.assertEqual(last.contacts, 4)

    def test_a_velocity_push_into_the_table_loads_the_spring_and_the_damper(self):
        arm = started_arm(worlds.box_on_table(height=1.0))
        last = run(arm, command(linear=(velocity(0.0), velocity(0.0), velocity(-10.0))), 300)[-1]
        # 3 mm of hand travel, 1 mm of it to the table: 2 mm of spring, 4 N (as apo's
        # simulator), and the wrist's damper, whose end still moves at 10 mm/s: for this cube
        # its vertical damping is decoupled and critical, 2 sqrt(k m) = 20 N s/m, so 0.2 N more.
        spring = 2.0 * (position_mm(last)[2] - arm.hand.position[2] / MM)
        damping = arm.wrist.damping_local[2, 2] * 0.010
        self.assertAlmostEqual(damping, 0.2, delta=1e-6)
        # The wrench is the period's average, the spring is read at its end: the spring grows by
        # 2 N/mm x 0.01 mm = 0.02 N a period.
        self.assertAlmostEqual(last.wrench[2], spring + damping, delta=0.02)
        self.assertAlmostEqual(spring, 4.0, delta=0.03)
        self.assertGreater(position_mm(last)[2], -BOUND)

    def test_sliding_friction_below_the_origin_is_balanced_by_the_normal_forces(self):
        # A cube held by the centre of its top face, pressed down and dragged along x: the
        # friction acts 20 mm below the origin, a moment of 20 mm x 1.5 N = 0.03 N m, which the
        # normal forces balance by shifting 6 mm forward (the box stays flat): the contact
        # torque about the origin is nil, as it is for minus apo's spring wrench.
        top_held = [worlds.box([-10, -10, -20], [10, 10, 0])]
        document = worlds.world(worlds.TABLE, top_held, start=[0, 0, 21, 0, 0, 0, 1], friction=0.3)
        arm = started_arm(document)
        run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-5.0))), 800)
        last = run(arm, command(linear=(velocity(10.0), velocity(0.0), force(-5.0))), 500)[-1]
        np.testing.assert_allclose(last.wrench[:3], [-1.5, 0.0, 5.0], atol=2e-3)
        np.testing.assert_allclose(last.wrench, wrench_of_spring(arm), atol=2e-3)

    def test_a_push_beside_the_contact_measures_its_torque_about_the_origin(self):
        # A cube held 20 mm to the side of its centre (the hand at x = 0, the cube over
        # x = 10 ... 30 mm), pressed down with 5 N. Flat, the table would push up under its
        # centre, 0.1 N m about -y, more than the wrist's 2 N m/rad holds without turning:
        # the cube tips onto its near edge (by 0.05 N m / 2 N m/rad = 25 mrad), and the torque
        # about the origin is that edge's, 10 mm x 5 N.
        beside = [worlds.box([10, -10, 0], [30, 10, 20])]
        document = worlds.world(worlds.TABLE, beside, start=[0, 0, 1, 0, 0, 0, 1])
        arm = started_arm(document)
        last = run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-5.0))), 1000)[-1]
        self.assertAlmostEqual(last.wrench[2], 5.0, delta=2e-3)
        self.assertAlmostEqual(last.wrench[4], -0.05, delta=1e-3)
        tilt = spatial.rotation_vector(last.pose.rotation)[1]
        self.assertAlmostEqual(tilt, -0.025, delta=1e-3)
        # Static friction at the edge holds what little the spring pulls sideways.
        np.testing.assert_allclose(last.wrench[[0, 1, 3, 5]], 0.0, atol=0.01)
        # At rest the contact wrench is minus the wrist's (apo's simulator's definition).
        np.testing.assert_allclose(last.wrench, wrench_of_spring(arm), atol=2e-3)

    def test_penetration_under_30_n_stays_within_the_stated_accuracy(self):
        centred = [worlds.box([-10, -10, -10], [10, 10, 10])]
        edge_down = spatial.from_rotation_vector(np.array([math.pi / 4, 0.0, 0.0]))
        corner = np.array([-1.0, -1.0, -1.0]) / math.sqrt(3)
        axis = np.cross(corner, [0.0, 0.0, -1.0])
        corner_down = spatial.from_rotation_vector(axis / np.linalg.norm(axis) * math.acos(corner[2] * -1.0))
        for name, rotation, height in (
            ("face", spatial.IDENTITY, 10.0),
            ("edge", edge_down, 10.0 * math.sqrt(2)),
            ("corner", corner_down, 10.0 * math.sqrt(3)),
        ):
            with self.subTest(contact=name):
                document = worlds.world(worlds.TABLE, centred, start=[0, 0, height + 0.5, *rotation])
                arm = started_arm(document)
                measured = run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-30.0))), 1200)
                self.assertAlmostEqual(measured[-1].wrench[2], 30.0, delta=0.01)
                depth = arm.penetration() / MM
                self.assertGreater(depth, 0.0)
                self.assertLess(depth, BOUND)


class Friction(unittest.TestCase):
    """A box on an incline of angle theta, pushed straight down (all three axes force
    controlled: -F vertically, 0 across), as gravity would: it must stick for tan(theta) < mu and
    slide for tan(theta) > mu."""

    def slip_mm(self, mu, tan_theta):
        theta = math.atan(tan_theta)
        rotation = worlds.rotation_about_y(theta)
        incline = [worlds.box([-100, -100, -10], [100, 100, 0], rotation=rotation)]
        tilt = [0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]
        arm = started_arm(worlds.world(incline, worlds.CUBE, start=[0, 0, 0, *tilt], friction=mu))
        push = command(linear=(force(0.0), force(0.0), force(-5.0)))
        measured = run(arm, push, 500)
        # The first 0.2 s load the spring; the distance slid in the last 0.3 s decides.
        slid = np.linalg.norm(position_mm(measured[-1]) - position_mm(measured[199]))
        return slid, measured[-1]

    def test_stick_below_and_slip_above_the_friction_angle(self):
        for mu in (0.3, 0.6):
            with self.subTest(mu=mu):
                stuck, at_rest = self.slip_mm(mu, 0.85 * mu)
                slid, _ = self.slip_mm(mu, 1.15 * mu)
                # Stuck: MuJoCo's friction is soft, so a loaded contact creeps; with impratio 100
                # it is about 0.01 mm/s near the limit, 3 um over 0.3 s. Sliding: the excess
                # force accelerates the box until the hand's 20 mm/s cap, millimetres.
                self.assertLess(stuck, 0.02)
                self.assertGreater(slid, 1.0)
                # At rest the incline holds the push exactly: 5 N straight up.
                np.testing.assert_allclose(at_rest.wrench[:3], [0.0, 0.0, 5.0], atol=2e-3)

    def test_sliding_friction_is_coulombs(self):
        arm = started_arm(worlds.box_on_table(height=0.5, friction=0.6))
        run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-5.0))), 600)
        measured = run(arm, command(linear=(velocity(20.0), velocity(0.0), force(-5.0))), 600)
        forces = np.array([m.wrench[:3] for m in measured[-300:]])
        # mu N = 3 N against the motion, steadily: the contacts' impedance ramp keeps a
        # sliding box from rocking on its edges (a stiff first touch makes it chatter by
        # a large fraction of the push).
        np.testing.assert_allclose(forces.mean(axis=0), [-3.0, 0.0, 5.0], atol=5e-3)
        self.assertLess(forces.std(axis=0).max(), 0.01)


class Insertion(unittest.TestCase):
    def test_the_t_peg_goes_down_the_slot_and_seats_with_clearance(self):
        # The T-peg's 35 mm stem in the U-block's 35 mm slot: with 0.2 mm of clearance it
        # slides down (0.1 mm per side) until its head sits on the towers and its stem's end
        # on the base at once, 0.1 mm lower than without clearance (the head's underside moved
        # up by that much in the peg's frame).
        document = worlds.t_peg_over_u_block(friction=0.3)
        document["start"] = [0, 10, 0, 0, 0, 0, 1]
        arm = support.station(document, clearance=0.2).open_arm()
        arm.start(None)
        last = run(arm, command(linear=(velocity(0.0), force(-5.0), velocity(0.0))), 900)[-1]
        x, y, z = position_mm(last)
        self.assertAlmostEqual(y, -0.1, delta=BOUND)
        self.assertLess(abs(x) + abs(z), 1e-6)
        np.testing.assert_allclose(last.wrench, [0.0, 5.0, 0.0, 0.0, 0.0, 0.0], atol=1e-3)
        # Both towers under the head (4 points each) and the stem's end on the base (4).
        self.assertEqual(last.contacts, 12)


class Start(unittest.TestCase):
    def test_a_start_inside_the_environment_is_refused(self):
        arm = support.station(worlds.box_on_table()).open_arm()
        with self.assertRaises(ArmFault) as caught:
            arm.start(Pose(np.array([0.0, 0.0, -2.0 * MM]), spatial.IDENTITY.copy()))
        self.assertIn("2 mm into the environment", str(caught.exception))
        # Half a millimetre is accepted (a perturbed start may graze the table).
        measured = arm.start(Pose(np.array([0.0, 0.0, -0.5 * MM]), spatial.IDENTITY.copy()))
        self.assertEqual(measured.time, 0.0)

    def test_start_resets_time_pose_and_hand(self):
        arm = started_arm(worlds.box_on_table(height=5.0))
        run(arm, command(linear=(velocity(10.0), velocity(0.0), velocity(0.0))), 100)
        measured = arm.start(None)
        self.assertEqual(measured.time, 0.0)
        np.testing.assert_allclose(position_mm(measured), [0.0, 0.0, 5.0], atol=1e-12)
        np.testing.assert_allclose(arm.hand.position, measured.pose.position, atol=1e-15)
        self.assertEqual(arm.measure().time, 0.0)

    def test_measure_does_not_advance_time(self):
        arm = started_arm(worlds.box_on_table(height=5.0))
        run(arm, command(), 3)
        self.assertAlmostEqual(arm.measure().time, 0.003, places=12)
        self.assertAlmostEqual(arm.measure().time, 0.003, places=12)

    def test_no_start_pose_anywhere_is_refused(self):
        arm = support.station(worlds.world(worlds.TABLE, worlds.CUBE)).open_arm()
        with self.assertRaises(ArmFault):
            arm.start(None)


if __name__ == "__main__":
    unittest.main()
