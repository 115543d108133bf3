"""The arm's side of the protocol: a TCP server that serves one client at a time, each session
on a fresh arm from the :class:`~apo_mujoco.arm.Station`.

A session is ``hello`` -> ``welcome``, ``start`` -> a measurement, then ``measure``,
``command`` and ``stop`` in any order, each answered at once with the request's ``seq`` (the
server echoes it; it does not require 0, 1, 2, ...). As in apo's own server:

* a line that is not a request is answered with an ``error`` (its ``seq`` when that much could
  be read, else ``null``) and ends the session, and so does a request out of place (anything
  before ``hello``, a second ``hello`` or ``start``, motion before ``start``);
* a request the arm refuses (a start pose inside the environment, axes that are not
  orthonormal, a diverged simulation) is answered with an ``error`` and the session goes on:
  the client decides.

When the client goes away the arm is stopped. The watchdog stops it too when, after a
``command``, no request arrives within its deadline: a real arm must not go on executing the
last command when its client has stalled or died without closing the connection.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass
from typing import Callable

from . import protocol
from .arm import Arm, ArmFault, Station
from .protocol import Refused, Unreadable


@dataclass
class SessionSummary:
    commands: int
    #: How many times the watchdog stopped the arm.
    watchdog_stops: int
    #: Why the session ended, in words.
    ended: str

    def line(self, number: int, peer: str) -> str:
        text = f"session {number} ({peer}): {self.commands} commands; {self.ended}"
        if self.watchdog_stops:
            text += f"; the watchdog stopped the arm {self.watchdog_stops} times"
        return text


class _Closed(Exception):
    """The connection ended (the message says how)."""


class LineReader:
    """Newline-terminated lines from a socket, at most ``protocol.MAX_LINE`` bytes each; keeps
    what follows a line for the next one."""

    def __init__(self, connection: socket.socket):
        self.connection = connection
        self.buffer = bytearray()

    def read_line(self) -> str:
        """The next line without its newline (and a ``\\r`` before it). Raises
        ``socket.timeout`` when the socket's timeout passes, :class:`_Closed` at the end of
        the stream and :class:`Unreadable` for a line too long or not UTF-8."""
        searched = 0
        while True:
            end = self.buffer.find(b"\n", searched)
            if end >= 0:
                raw = bytes(self.buffer[:end])
                del self.buffer[: end + 1]
                if raw.endswith(b"\r"):
                    raw = raw[:-1]
                if len(raw) > protocol.MAX_LINE:
                    raise Unreadable(f"a line longer than {protocol.MAX_LINE} bytes")
                try:
                    return raw.decode("utf-8")
                except UnicodeDecodeError:
                    raise Unreadable("the line is not UTF-8") from None
            searched = len(self.buffer)
            if len(self.buffer) > protocol.MAX_LINE + 1:
                raise Unreadable(f"a line longer than {protocol.MAX_LINE} bytes")
            try:
                chunk = self.connection.recv(65536)
            except (ConnectionResetError, ConnectionAbortedError) as error:
                raise _Closed(f"the connection was reset ({error.strerror})") from None
            if not chunk:
                raise _Closed(
                    "the client closed the connection"
                    if not self.buffer
                    else "the client closed the connection inside a line"
                )
            self.buffer += chunk


class Session:
    """One client's session: the protocol's state machine over an arm."""

    def __init__(self, connection: socket.socket, station: Station, watchdog: float | None):
        self.connection = connection
        self.station = station
        self.watchdog = watchdog
        self.reader = LineReader(connection)
        self.arm: Arm | None = None
        self.greeted = False
        self.started = False
        #: A command ran and neither stop nor the watchdog has stopped the arm since.
        self.moving = False
        self.summary = SessionSummary(commands=0, watchdog_stops=0, ended="")

    def run(self) -> SessionSummary:
        try:
            self.summary.ended = self._loop()
        finally:
            if self.arm is not None and self.started:
                self.arm.stop()
        return self.summary

    def _loop(self) -> str:
        while True:
            self.connection.settimeout(self.watchdog if self.moving else None)
            try:
                text = self.reader.read_line()
            except socket.timeout:
                # The client is late: hold the arm, then wait for it as long as it takes.
                self.arm.stop()
                self.moving = False
                self.summary.watchdog_stops += 1
                continue
            except _Closed as closed:
                return str(closed)
            except Unreadable as fault:
                self._send(protocol.error(fault.seq, str(fault)))
                return f"an unreadable request: {fault}"
            try:
                request = protocol.parse_request(text)
            except Unreadable as fault:
                self._send(protocol.error(fault.seq, str(fault)))
                return str(fault)
            out_of_place = self._out_of_place(request)
            if out_of_place is not None:
                self._send(protocol.error(request.seq, out_of_place))
                return out_of_place
            try:
                reply = self._answer(request)
            except (ArmFault, Refused) as fault:
                reply = protocol.error(request.seq, str(fault))
            if not self._send(reply):
                return "the client went away before the reply"

    def _out_of_place(self, request: protocol.Request) -> str | None:
        """Why ``request`` cannot come now, or None."""
        if not self.greeted and request.kind != "hello":
            return f"`{request.kind}` before `hello`"
        if self.greeted and request.kind == "hello":
            return "a second `hello`"
        if self.started and request.kind == "start":
            return "a second `start` (one task per session)"
        if not self.started and request.kind in ("measure", "command"):
            return f"`{request.kind}` before `start`"
        return None

    def _answer(self, request: protocol.Request) -> dict:
        kind, seq = request.kind, request.seq
        if kind == "hello":
            if request.protocol != protocol.PROTOCOL:
                raise Refused(
                    f"protocol {request.protocol} is not supported; this driver speaks {protocol.PROTOCOL}"
                )
            self.greeted = True
            return protocol.welcome(seq, self.station.name, self.station.period, self.station.accuracy())
        if kind == "start":
            if self.arm is None:
                self.arm = self.station.open_arm()
            measured = self.arm.start(request.pose)
            self.started = True
            return protocol.measurement(seq, measured)
        if kind == "stop":
            if self.started:
                self.arm.stop()
            self.moving = False
            return protocol.stopped(seq)
        if kind == "measure":
            return protocol.measurement(seq, self.arm.measure())
        protocol.check_axes(request.command)
        self.summary.commands += 1
        self.moving = True
        return protocol.measurement(seq, self.arm.command(request.command))

    def _send(self, message: dict) -> bool:
        try:
            data = protocol.line(message)
        except ValueError:
            # A measurement with a NaN: JSON cannot carry it, and the client must not get it.
            data = protocol.line(protocol.error(message.get("seq"), "the arm's measurement is not finite"))
        try:
            self.connection.settimeout(None)
            self.connection.sendall(data)
            return True
        except OSError:
            return False


def serve(
    listener: socket.socket,
    station: Station,
    watchdog: float | None,
    once: bool,
    log: Callable[[str], None],
) -> None:
    """Serves sessions one at a time on ``listener`` (only one with ``once``), logging a line
    per finished session."""
    sessions = 0
    while True:
        try:
            connection, peer = listener.accept()
        except OSError as error:
            log(f"cannot accept a connection: {error}")
            continue
        sessions += 1
        with connection:
            # One small message each way per period: never wait to coalesce them.
            connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            summary = Session(connection, station, watchdog).run()
        log(summary.line(sessions, f"{peer[0]}:{peer[1]}"))
        if once:
            return
