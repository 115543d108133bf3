"""Helpers for the tests: a simulated arm on a world document, commands in apo's units, and a
line-protocol client."""

from __future__ import annotations

import json
import socket

import numpy as np

from apo_mujoco.arm import Command, Pose, Setpoint
from apo_mujoco.engine import SimulatedArm, SimulatedStation
from apo_mujoco.model import PhysicsSettings, accuracy, build
from apo_mujoco.world import from_document
from apo_mujoco.wrist import Wrist, WristSettings

MM = 1e-3
IDENTITY = np.eye(3)


def station(document: dict, report_contacts: bool = True, clearance: float = 0.0, **physics) -> SimulatedStation:
    """The simulated arm's station on ``document`` with the driver's defaults (SI ``physics``
    overrides), as the command line builds it."""
    world = from_document(document).with_clearance(clearance)
    if world.friction is not None:
        physics.setdefault("friction", world.friction)
    settings = PhysicsSettings(**physics)
    scene = build(world, settings)
    start = None
    if world.start is not None:
        start = Pose(np.array(world.start[:3]) * MM, np.array(world.start[3:]))
    return SimulatedStation(
        name="test",
        scene=scene,
        wrist=Wrist(WristSettings(), scene.mass_matrix),
        default_start=start,
        max_start_penetration=1.0 * MM,
        report_contacts=report_contacts,
        accuracy=accuracy(world, settings),
    )


def started_arm(document: dict, **physics) -> SimulatedArm:
    arm = station(document, **physics).open_arm()
    arm.start(None)
    return arm


def velocity(v: float) -> Setpoint:
    """A velocity set-point in apo's units along a linear axis (mm/s)."""
    return Setpoint("velocity", v * MM)


def turning(w: float) -> Setpoint:
    """An angular velocity set-point (rad/s)."""
    return Setpoint("velocity", w)


def force(f: float) -> Setpoint:
    return Setpoint("force", f)


STILL = (velocity(0.0),) * 3


def command(linear=STILL, angular=STILL, origin=(0.0, 0.0, 0.0), linear_axes=IDENTITY, angular_axes=IDENTITY) -> Command:
    """A command with ``origin`` in mm."""
    return Command(
        origin=np.array(origin, dtype=float) * MM,
        linear_axes=np.asarray(linear_axes, dtype=float),
        linear=tuple(linear),
        angular_axes=np.asarray(angular_axes, dtype=float),
        angular=tuple(angular),
    )


def run(arm: SimulatedArm, cmd: Command, periods: int):
    """The measurements of ``periods`` commands."""
    return [arm.command(cmd) for _ in range(periods)]


def position_mm(measurement) -> np.ndarray:
    return measurement.pose.position / MM


class Client:
    """One connection speaking the line protocol: ``ask`` sends a message and reads the reply."""

    def __init__(self, port: int, host: str = "127.0.0.1", timeout: float = 10.0):
        self.socket = socket.create_connection((host, port), timeout=timeout)
        self.socket.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.file = self.socket.makefile("rwb")

    def send_line(self, text: str | bytes) -> None:
        data = text if isinstance(text, bytes) else text.encode("utf-8")
        self.file.write(data if data.endswith(b"\n") else data + b"\n")
        self.file.flush()

    def read(self) -> dict | None:
        """The next reply, or None when the arm closed the connection."""
        line = self.file.readline()
        return json.loads(line) if line else None

    def ask(self, message: dict) -> dict | None:
        self.send_line(json.dumps(message))
        return self.read()

    def close(self) -> None:
        self.file.close()
        self.socket.close()


def wire_command(seq: int, linear=None, angular=None, origin=(0.0, 0.0, 0.0), axes=None, precise=False) -> dict:
    """A ``command`` message as apo writes it (mm, mm/s, N)."""
    axes = axes if axes is not None else [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    return {
        "type": "command",
        "seq": seq,
        "origin": list(origin),
        "linear_axes": axes,
        "linear": linear or [{"velocity": 0.0}] * 3,
        "angular_axes": axes,
        "angular": angular or [{"velocity": 0.0}] * 3,
        "precise": precise,
    }
