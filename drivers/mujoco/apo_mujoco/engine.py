"""The simulated arm: a MuJoCo simulation of the held object on the wrist, one control period
per command (``start``, ``measure``, ``command``, ``stop``, the calls the protocol server
makes). SI units throughout; the protocol module converts to apo's millimetres.

Each ``command`` runs ``substeps`` engine steps. Before each step the hand is placed on its
straight path for the period (the twist of :meth:`Wrist.twist` is fixed at the period's start,
as apo's simulator fixes it), and the wrist's spring-damper wrench is applied to the object as
an external force (``xfrc_applied``, which MuJoCo applies at the centre of mass, so the torque
is moved there). The measured wrench is the contact wrench on the object from the engine's
contact forces, averaged over the period's steps.
"""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from . import spatial
from .arm import ArmFault, Command, Measurement, Pose
from .model import Scene
from .wrist import Twist, Wrist

#: The largest product of the highest wrist frequency and the time step that is integrated
#: stably: the wrist's force is explicit in each step (semi-implicit Euler with explicit,
#: critical damping loses stability near 0.8; this keeps a margin).
MAX_FREQUENCY_STEP = 0.5


#: MuJoCo's warnings since the last start. By default MuJoCo prints them on stdout (where this
#: driver's own lines go) and appends them to MUJOCO_LOG.TXT in the working directory; here a
#: warning becomes part of the arm's fault message instead.
_warnings: deque[str] = deque(maxlen=4)
mujoco.set_mju_user_warning(_warnings.append)


def to_mujoco_quaternion(q: np.ndarray) -> np.ndarray:
    return np.array([q[3], q[0], q[1], q[2]])


def from_mujoco_quaternion(q: np.ndarray) -> np.ndarray:
    return np.array([q[1], q[2], q[3], q[0]])


class SimulatedArm:
    """One session's arm on a compiled scene (a fresh engine state per arm)."""

    def __init__(
        self,
        scene: Scene,
        wrist: Wrist,
        default_start: Pose | None,
        max_start_penetration: float,
        report_contacts: bool,
    ):
        """``default_start``: where a ``start`` without a pose starts (None: it is refused);
        ``max_start_penetration`` (m): a start pose deeper into the environment is refused;
        ``report_contacts``: whether measurements carry the number of contacts."""
        self.scene = scene
        self.default_start = default_start
        self.report_contacts = report_contacts
        self.wrist = wrist
        self.max_start_penetration = max_start_penetration
        self.period = scene.settings.period
        self.data = mujoco.MjData(scene.model)
        self.hand: Pose | None = None
        self.time = 0.0
        self.stopped = True
        self.fault: str | None = None
        self.last: Measurement | None = None
        # The free joint's position and velocity addresses.
        joint = scene.model.body_jntadr[scene.held_body]
        self.qpos = scene.model.jnt_qposadr[joint]
        self.qvel = scene.model.jnt_dofadr[joint]
        self._local_force = np.zeros(6)

    # -- the protocol's requests ------------------------------------------------------------

    def start(self, pose: Pose | None) -> Measurement:
        """Resets the simulation with the object (and the hand, the spring at rest) at
        ``pose``; refuses a pose that puts the object into the environment."""
        if pose is None:
            if self.default_start is None:
                raise ArmFault("`start` has no pose and the world file gives no `start`")
            pose = self.default_start
        mujoco.mj_resetData(self.scene.model, self.data)
        _warnings.clear()
        self.data.qpos[self.qpos : self.qpos + 3] = pose.position
        self.data.qpos[self.qpos + 3 : self.qpos + 7] = to_mujoco_quaternion(pose.rotation)
        mujoco.mj_forward(self.scene.model, self.data)
        depth = self.penetration()
        if depth > self.max_start_penetration:
            raise ArmFault(
                f"the start pose puts the held object {depth * 1e3:.3g} mm into the environment "
                f"(at most {self.max_start_penetration * 1e3:g} mm is accepted)"
            )
        self.hand = pose.copy()
        self.time = 0.0
        self.stopped = True
        self.fault = None
        self.last = Measurement(self.time, self.held_pose(), self.contact_wrench(), self._contacts_now())
        return self.last

    def measure(self) -> Measurement:
        """The last measurement (the time does not advance)."""
        self._check()
        return self.last

    def command(self, command: Command) -> Measurement:
        """One control period of ``command``; the measurement at its end."""
        self._check()
        self.stopped = False
        model, data = self.scene.model, self.data
        start_hand = self.hand
        held = self.held_pose()
        twist = self.wrist.twist(command, start_hand, held)
        damping = self.wrist.damping(spatial.to_matrix(held.rotation))
        ipos = model.body_ipos[self.scene.held_body]
        steps = self.scene.settings.substeps
        dt = model.opt.timestep
        wrench = np.zeros(6)
        for step in range(steps):
            # The hand where the twist has it at the beginning of this step.
            self.hand = twist.moved(start_hand, step * dt)
            self._apply_wrist(twist, damping, ipos)
            mujoco.mj_step(model, data)
            # After mj_step the contacts and positions are those the step started from.
            if data.ncon:
                wrench += self.contact_wrench()
        if not self._healthy():
            said = f" (MuJoCo: {' '.join(_warnings[-1].split())})" if _warnings else ""
            self.fault = (
                f"the simulation diverged in the period ending at t = {self.time + self.period:.6g} s{said}; "
                "raise --substeps, or lower the wrist or contact stiffness"
            )
            raise ArmFault(self.fault)
        self.hand = twist.moved(start_hand, self.period)
        self.data.xfrc_applied[self.scene.held_body] = 0.0
        # The clock counts periods (time = n * period, not a sum of rounded steps).
        self.time = round(self.time / self.period + 1) * self.period
        # The contact count is that of the period's last step (a quarter period old by default):
        # another collision pass for the end state would cost a step's time.
        self.last = Measurement(self.time, self.held_pose(), wrench / steps, self._contacts_now())
        return self.last

    def stop(self) -> None:
        """Holds the hand where it is. Between commands the simulation does not run, so the
        hand already holds; the flag records that the arm was stopped."""
        self.stopped = True

    # -- the engine ---------------------------------------------------------------------------

    def held_pose(self) -> Pose:
        q = self.data.qpos
        return Pose(q[self.qpos : self.qpos + 3].copy(), from_mujoco_quaternion(q[self.qpos + 3 : self.qpos + 7]))

    def _apply_wrist(self, twist: Twist, damping: np.ndarray, centre_of_mass: np.ndarray) -> None:
        """Sets the wrist's wrench on the object as the engine's external force for the next
        step; ``centre_of_mass`` is in the object's frame."""
        # From the state itself: the engine's derived quantities (xpos, xmat) are those of the
        # previous step's start until the next step computes them.
        held = self.held_pose()
        rotation = spatial.to_matrix(held.rotation)
        v = self.data.qvel[self.qvel : self.qvel + 6]
        # A free joint's linear velocity is that of the body's origin in world axes, its
        # angular velocity is in the body's axes.
        relative = np.empty(6)
        relative[:3] = twist.velocity_at(self.hand.position) - v[:3]
        relative[3:] = twist.angular - rotation @ v[3:]
        wrench = self.wrist.wrench(self.hand, held, relative, damping)
        # MuJoCo applies xfrc_applied at the centre of mass: move the torque there (the lever
        # from the centre of mass to the origin, where the wrist's force acts).
        lever = -(rotation @ centre_of_mass)
        applied = self.data.xfrc_applied[self.scene.held_body]
        applied[:3] = wrench[:3]
        applied[3:] = wrench[3:] + spatial.cross(lever, wrench[:3])

    def _sign(self, geom1: int, geom2: int) -> float:
        """How a contact's force acts on the held object: MuJoCo's contact force acts on geom2
        along the normal (which points from geom1 to geom2) and on geom1 against it; 0 for a
        contact not between the held object and the environment."""
        if geom2 in self.scene.held_geoms and geom1 in self.scene.environment_geoms:
            return 1.0
        if geom1 in self.scene.held_geoms and geom2 in self.scene.environment_geoms:
            return -1.0
        return 0.0

    def contact_wrench(self) -> np.ndarray:
        """The environment's wrench on the object (N, N m about its origin), world axes: the
        sum over the held-environment contacts of each contact's force (``mj_contactForce``,
        in the contact frame) turned to world axes, and its moment about the object's origin.
        In Python floats: numpy's per-call cost would dominate for a handful of contacts."""
        n = self.data.ncon
        if n == 0:
            return np.zeros(6)
        contacts = self.data.contact
        geoms, frames, points = contacts.geom[:n].tolist(), contacts.frame[:n].tolist(), contacts.pos[:n].tolist()
        ox, oy, oz = self.data.xpos[self.scene.held_body].tolist()
        fx = fy = fz = tx = ty = tz = 0.0
        for i in range(n):
            sign = self._sign(*geoms[i])
            if sign == 0.0:
                continue
            mujoco.mj_contactForce(self.scene.model, self.data, i, self._local_force)
            normal, first, second = (sign * f for f in self._local_force[:3].tolist())
            # The frame's rows are the normal and the two tangents in world axes: f = frame^T f_local.
            r = frames[i]
            wx = normal * r[0] + first * r[3] + second * r[6]
            wy = normal * r[1] + first * r[4] + second * r[7]
            wz = normal * r[2] + first * r[5] + second * r[8]
            ax, ay, az = points[i][0] - ox, points[i][1] - oy, points[i][2] - oz
            fx, fy, fz = fx + wx, fy + wy, fz + wz
            tx, ty, tz = tx + ay * wz - az * wy, ty + az * wx - ax * wz, tz + ax * wy - ay * wx
        return np.array([fx, fy, fz, tx, ty, tz])

    def _held_contacts(self) -> list[int]:
        """The indices of the engine's contacts between the held object and the environment."""
        geoms = self.data.contact.geom[: self.data.ncon].tolist()
        return [i for i, (g1, g2) in enumerate(geoms) if self._sign(g1, g2) != 0.0]

    def _contacts_now(self) -> int | None:
        return len(self._held_contacts()) if self.report_contacts else None

    def penetration(self) -> float:
        """m: the deepest penetration among the held-environment contacts (0 when none)."""
        depths = [-float(self.data.contact.dist[i]) for i in self._held_contacts()]
        return max(depths + [0.0])

    def _healthy(self) -> bool:
        """No warning of a bad acceleration or position since the start (the engine's
        counters accumulate) and a finite state."""
        d = self.data
        bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number + d.warning[mujoco.mjtWarning.mjWARN_BADQPOS].number
        return bad == 0 and bool(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))

    def _check(self) -> None:
        if self.fault is not None:
            raise ArmFault(self.fault)
        if self.last is None:
            raise ArmFault("the arm has not been started")


class SimulatedStation:
    """The simulated arm as the server sees it: its welcome and a fresh arm per session on
    the one compiled scene."""

    def __init__(
        self,
        name: str,
        scene: Scene,
        wrist: Wrist,
        default_start: Pose | None,
        max_start_penetration: float,
        report_contacts: bool,
        accuracy: dict | None,
    ):
        self.name = name
        self.period = scene.settings.period
        self.scene = scene
        self.wrist = wrist
        self.default_start = default_start
        self.max_start_penetration = max_start_penetration
        self.report_contacts = report_contacts
        self._accuracy = accuracy

    def accuracy(self) -> dict | None:
        return self._accuracy

    def open_arm(self) -> SimulatedArm:
        return SimulatedArm(
            self.scene, self.wrist, self.default_start, self.max_start_penetration, self.report_contacts
        )
