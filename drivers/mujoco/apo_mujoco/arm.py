"""What the protocol server needs of an arm: the types it passes (poses, hybrid commands,
measurements, SI units) and the two interfaces a driver implements, :class:`Station` (the
arm's description and a fresh arm per session) and :class:`Arm` (one session's requests).

The MuJoCo simulation implements them in ``engine.py``; a driver for a real arm implements the
same two classes over its own controller and reuses ``protocol.py``, ``server.py`` and the
hybrid controller of ``wrist.py`` as they are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class Pose:
    """A frame in the world: position (m) and unit quaternion ``(qx, qy, qz, qw)``."""

    position: np.ndarray
    rotation: np.ndarray

    def copy(self) -> Pose:
        return Pose(self.position.copy(), self.rotation.copy())


@dataclass(frozen=True)
class Setpoint:
    """One task-frame axis: ``kind`` is ``"velocity"`` (m/s or rad/s) or ``"force"``
    (N or N m: what the object exerts on the environment along or about the axis)."""

    kind: str
    value: float


@dataclass(frozen=True)
class Command:
    """One control period of a hybrid motion (apo's ``HybridCommand``), SI units. The axes are
    the columns of ``linear_axes`` and ``angular_axes`` (orthonormal, world frame); linear
    velocities are those of the hand's point at ``origin``, rotations about axes through it."""

    origin: np.ndarray
    linear_axes: np.ndarray
    linear: tuple[Setpoint, Setpoint, Setpoint]
    angular_axes: np.ndarray
    angular: tuple[Setpoint, Setpoint, Setpoint]
    precise: bool = False


@dataclass(frozen=True)
class Measurement:
    """What the arm reports: time (s since ``start``), the held object's pose, the contact
    wrench on it ``(force N, torque N m about its origin)``, world axes, and the number of
    point contacts when the arm knows it (``None``: it does not)."""

    time: float
    pose: Pose
    wrench: np.ndarray
    contacts: int | None = None


class ArmFault(Exception):
    """A request the arm refuses or cannot carry out; the message is for the client. The
    session goes on (the client decides what to do)."""


class Arm(Protocol):
    """One session's arm. Every call answers at once; :meth:`command` runs one period."""

    def start(self, pose: Pose | None) -> Measurement:
        """Starts the task with the object at ``pose`` (``None``: the arm's default start)."""

    def measure(self) -> Measurement:
        """The current measurement, without moving."""

    def command(self, command: Command) -> Measurement:
        """Runs ``command`` for one control period; the measurement at its end."""

    def stop(self) -> None:
        """Stops all motion: the hand holds its pose (also called by the watchdog)."""


class Station(Protocol):
    """The arm as the server describes it in ``welcome``, and a fresh arm per session."""

    #: The arm's name in ``welcome``.
    name: str
    #: s: the control period.
    period: float

    def accuracy(self) -> dict | None:
        """The welcome's ``accuracy`` (``position`` mm, ``angle`` rad, ``force`` N), or None."""

    def open_arm(self) -> Arm:
        """The arm for a new session."""
