"""apo's remote-arm protocol, version 1, on the wire: reading requests, writing replies.

Each message is one JSON object on one line. This module turns a request line into a
:class:`Request` (or raises :class:`Unreadable`, saying why) and a reply into its line, and it
is where apo's units meet the driver's: on the wire lengths are millimetres, inside the driver
metres (angles rad, time s, force N, torque N m on both sides).

Reading is strict where apo's own server is (every field of a request present and of its type,
every number finite; JSON has no NaN or infinity, and a number too large for a float is refused
too) and lenient where the protocol says so (fields it does not know are ignored).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .arm import Command, Measurement, Pose, Setpoint
from .spatial import normalised_pose

PROTOCOL = 1
#: Bytes: the longest line either side accepts (newline excluded).
MAX_LINE = 1 << 20
MM = 1e-3

UNITS = {"length": "mm", "angle": "rad", "time": "s", "force": "N", "torque": "Nm"}
FRAMES = {"pose": "held_in_environment", "axes": "environment", "torque_origin": "held"}

REQUEST_TYPES = ("hello", "start", "measure", "command", "stop")


class Unreadable(Exception):
    """A request line that is not a request: ``seq`` is its ``seq`` when that much could be
    read (``None`` otherwise), the message says what is wrong."""

    def __init__(self, message: str, seq: int | None = None):
        super().__init__(message)
        self.seq = seq


class Refused(Exception):
    """A well-formed request the driver does not carry out (the session goes on)."""


@dataclass(frozen=True)
class Request:
    """One request: its ``type`` and ``seq``, and what its type carries (SI units):
    ``protocol`` (hello), ``pose`` (start, optional), ``command`` (command)."""

    kind: str
    seq: int
    protocol: int | None = None
    pose: Pose | None = None
    command: Command | None = None


def parse_request(line: str) -> Request:
    """The request on ``line`` (without its newline); raises :class:`Unreadable`."""
    try:
        message = json.loads(line, parse_constant=_no_constant, parse_float=_finite_float)
    except json.JSONDecodeError as error:
        raise Unreadable(f"cannot read the request: {error.msg} at column {error.colno}") from None
    except ValueError as error:
        raise Unreadable(f"cannot read the request: {error}") from None
    if not isinstance(message, dict):
        raise Unreadable("cannot read the request: it is not a JSON object")
    seq = message.get("seq")
    if isinstance(seq, bool) or not isinstance(seq, int) or seq < 0:
        raise Unreadable("cannot read the request: `seq` must be a non-negative integer")
    kind = message.get("type")
    if kind not in REQUEST_TYPES:
        raise Unreadable(
            f"cannot read the request: unknown `type` {json.dumps(kind)} "
            f"(expected one of {', '.join(REQUEST_TYPES)})",
            seq,
        )
    reader = _Fields(message, kind, seq)
    if kind == "hello":
        return Request(kind, seq, protocol=reader.integer("protocol"))
    if kind == "start":
        if message.get("pose") is None:
            return Request(kind, seq)
        return Request(kind, seq, pose=reader.pose("pose"))
    if kind == "command":
        return Request(kind, seq, command=reader.command())
    return Request(kind, seq)


def _no_constant(name: str) -> Any:
    raise ValueError(f"`{name}` is not a JSON number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text} is out of range")
    return value


class _Fields:
    """Reads the fields of one request, raising :class:`Unreadable` with its ``seq``."""

    def __init__(self, message: dict, kind: str, seq: int):
        self.message, self.kind, self.seq = message, kind, seq

    def fail(self, field: str, expected: str):
        raise Unreadable(f"cannot read the request: `{self.kind}` needs `{field}`: {expected}", self.seq)

    def integer(self, field: str) -> int:
        value = self.message.get(field)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(field, "an integer")
        return value

    def numbers(self, value: Any, count: int, field: str) -> list[float]:
        if not isinstance(value, list) or len(value) != count or not all(_is_number(x) for x in value):
            self.fail(field, f"{count} numbers")
        try:
            return [float(x) for x in value]
        except OverflowError:  # an integer too large for a float
            self.fail(field, f"{count} numbers within range")

    def pose(self, field: str) -> Pose:
        values = self.numbers(self.message.get(field), 7, field)
        # Like apo: a quaternion off unit length by more than 1e-3 is refused, closer normalised.
        values = normalised_pose(values, f"`{field}`", Unreadable)
        return Pose(np.array(values[:3]) * MM, np.array(values[3:]))

    def axes(self, field: str) -> np.ndarray:
        columns = self.message.get(field)
        if not isinstance(columns, list) or len(columns) != 3:
            self.fail(field, "three unit vectors (the task frame's columns)")
        return np.array([self.numbers(c, 3, field) for c in columns]).T

    def setpoints(self, field: str, scale: float) -> tuple[Setpoint, Setpoint, Setpoint]:
        values = self.message.get(field)
        expected = 'three set-points, each {"velocity": v} or {"force": f}'
        if not isinstance(values, list) or len(values) != 3:
            self.fail(field, expected)
        setpoints = []
        for value in values:
            if not isinstance(value, dict) or len(value) != 1:
                self.fail(field, expected)
            ((kind, number),) = value.items()
            if kind not in ("velocity", "force") or not _is_number(number):
                self.fail(field, expected)
            # Velocities along linear axes are mm/s on the wire; forces and angular rates are SI.
            setpoints.append(Setpoint(kind, float(number) * (scale if kind == "velocity" else 1.0)))
        return tuple(setpoints)

    def command(self) -> Command:
        precise = self.message.get("precise")
        if not isinstance(precise, bool):
            self.fail("precise", "true or false")
        return Command(
            origin=np.array(self.numbers(self.message.get("origin"), 3, "origin")) * MM,
            linear_axes=self.axes("linear_axes"),
            linear=self.setpoints("linear", MM),
            angular_axes=self.axes("angular_axes"),
            angular=self.setpoints("angular", 1.0),
            precise=precise,
        )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_axes(command: Command) -> None:
    """Raises :class:`Refused` unless both triads are orthonormal (to 1e-6, as apo checks)."""
    for name, axes in (("linear_axes", command.linear_axes), ("angular_axes", command.angular_axes)):
        error = float(np.max(np.abs(axes.T @ axes - np.eye(3))))
        if error > 1e-6:
            raise Refused(f"`{name}` are not orthonormal (error {error:.2e})")


# -- replies ----------------------------------------------------------------------------------


def line(message: dict) -> bytes:
    """One message as the bytes sent: compact JSON, then a newline. A NaN or infinity raises
    ValueError (JSON has none): the caller answers with an error instead."""
    return (json.dumps(message, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


def welcome(seq: int, arm: str, period: float, accuracy: dict | None) -> dict:
    message = {
        "type": "welcome",
        "seq": seq,
        "protocol": PROTOCOL,
        "arm": arm,
        "period": period,
        "units": UNITS,
        "frames": FRAMES,
    }
    if accuracy is not None:
        message["accuracy"] = accuracy
    return message


def measurement(seq: int, m: Measurement) -> dict:
    """A measurement; ``contacts`` only when the arm knows it (a real arm does not)."""
    position = m.pose.position / MM
    message = {
        "type": "measurement",
        "seq": seq,
        "time": m.time,
        "pose": [float(x) for x in position] + [float(q) for q in m.pose.rotation],
        "wrench": [float(x) for x in m.wrench],
    }
    if m.contacts is not None:
        message["contacts"] = m.contacts
    return message


def stopped(seq: int) -> dict:
    return {"type": "stopped", "seq": seq}


def error(seq: int | None, message: str) -> dict:
    return {"type": "error", "seq": seq, "message": message}
