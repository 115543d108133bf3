"""The protocol as docs/protocol.md specifies it, over TCP against the server in a thread: the
handshake, the message shapes, seq numbers, error replies, the session's end, the watchdog."""

import json
import socket
import threading
import time
import unittest

import numpy as np

import support
import worlds
from apo_mujoco.arm import Measurement, Pose
from apo_mujoco.server import serve
from support import Client, wire_command

UNITS = {"length": "mm", "angle": "rad", "time": "s", "force": "N", "torque": "Nm"}
FRAMES = {"pose": "held_in_environment", "axes": "environment", "torque_origin": "held"}
HELLO = {"type": "hello", "seq": 0, "protocol": 1, "client": "apo 0.1.0"}


class RecordingArm:
    """An arm that records the calls the server makes (for the watchdog and the session's end)."""

    def __init__(self):
        self.calls = []

    def _measurement(self):
        return Measurement(0.0, Pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])), np.zeros(6))

    def start(self, pose):
        self.calls.append("start")
        return self._measurement()

    def measure(self):
        self.calls.append("measure")
        return self._measurement()

    def command(self, command):
        self.calls.append("command")
        return self._measurement()

    def stop(self):
        self.calls.append("stop")


class RecordingStation:
    name = "recording arm"
    period = 0.001

    def __init__(self):
        self.arm = RecordingArm()

    def accuracy(self):
        return None

    def open_arm(self):
        return self.arm


class Served(unittest.TestCase):
    """Each test serves one session (``--once``) on a free port."""

    station_factory = staticmethod(lambda: support.station(worlds.box_on_table(height=5.0)))
    watchdog = None

    def setUp(self):
        self.station = self.station_factory()
        listener = socket.create_server(("127.0.0.1", 0))
        self.port = listener.getsockname()[1]
        self.log = []
        self.thread = threading.Thread(
            target=lambda: (serve(listener, self.station, self.watchdog, True, self.log.append), listener.close()),
            daemon=True,
        )
        self.thread.start()
        self.client = Client(self.port)

    def tearDown(self):
        self.client.close()
        self.thread.join(timeout=10)

    def session_line(self):
        """The server's line for the finished session."""
        self.client.close()
        self.thread.join(timeout=10)
        self.assertFalse(self.thread.is_alive())
        (line,) = self.log
        return line

    def assert_error_ends_session(self, reply, seq, *words):
        self.assertEqual(reply["type"], "error")
        self.assertEqual(reply["seq"], seq)
        for word in words:
            self.assertIn(word, reply["message"])
        self.assertIsNone(self.client.read(), "the arm closes the connection")

    def greet_and_start(self, pose=None):
        self.assertEqual(self.client.ask(HELLO)["type"], "welcome")
        start = {"type": "start", "seq": 1}
        if pose is not None:
            start["pose"] = pose
        reply = self.client.ask(start)
        self.assertEqual(reply["type"], "measurement", reply)
        return reply


class Session(Served):
    def test_the_welcome_states_version_period_units_and_frames(self):
        welcome = self.client.ask(HELLO)
        self.assertEqual(welcome["type"], "welcome")
        self.assertEqual(welcome["seq"], 0)
        self.assertEqual(welcome["protocol"], 1)
        self.assertEqual(welcome["period"], 0.001)
        self.assertEqual(welcome["units"], UNITS)
        self.assertEqual(welcome["frames"], FRAMES)
        self.assertIsInstance(welcome["arm"], str)
        accuracy = welcome["accuracy"]
        self.assertEqual(set(accuracy), {"position", "angle", "force"})
        # The default contacts rest at most ~0.016 mm deep under 30 N.
        self.assertTrue(0.0 < accuracy["position"] < 0.05, accuracy)
        self.assertTrue(0.0 < accuracy["angle"] < 0.01, accuracy)

    def test_a_session_has_the_documented_shapes_and_echoes_each_seq(self):
        started = self.greet_and_start(pose=[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0])
        self.assertEqual(set(started), {"type", "seq", "time", "pose", "wrench", "contacts"})
        self.assertEqual(started["seq"], 1)
        self.assertEqual(started["time"], 0.0)
        np.testing.assert_allclose(started["pose"], [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0], atol=1e-12)
        self.assertEqual(started["wrench"], [0.0] * 6)
        self.assertEqual(started["contacts"], 0)
        moved = self.client.ask(wire_command(2, linear=[{"velocity": 10.0}, {"velocity": 0.0}, {"velocity": 0.0}]))
        self.assertEqual((moved["type"], moved["seq"], moved["time"]), ("measurement", 2, 0.001))
        # The hand moved 0.01 mm; the object, starting from rest on the wrist, less.
        self.assertTrue(1.0 < moved["pose"][0] < 1.01, moved["pose"])
        self.assertEqual(len(moved["pose"]), 7)
        self.assertEqual(len(moved["wrench"]), 6)
        measured = self.client.ask({"type": "measure", "seq": 3})
        self.assertEqual((measured["seq"], measured["time"]), (3, 0.001))
        self.assertEqual(measured["pose"], moved["pose"])
        self.assertEqual(self.client.ask({"type": "stop", "seq": 4}), {"type": "stopped", "seq": 4})
        # A later command moves again.
        again = self.client.ask(wire_command(5, linear=[{"velocity": 10.0}, {"velocity": 0.0}, {"velocity": 0.0}]))
        self.assertEqual((again["seq"], again["time"]), (5, 0.002))
        self.assertIn("2 commands; the client closed the connection", self.session_line())

    def test_each_line_is_one_compact_json_object_with_a_newline(self):
        self.client.send_line(json.dumps(HELLO))
        raw = self.client.file.readline()
        self.assertTrue(raw.endswith(b"\n") and raw.count(b"\n") == 1)
        self.assertNotIn(b" ", raw.replace(b"apo-mujoco", b"").replace(b"test", b""))

    def test_a_start_without_pose_starts_at_the_world_files_start(self):
        started = self.greet_and_start()
        np.testing.assert_allclose(started["pose"], [0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 1.0], atol=1e-12)

    def test_a_crlf_line_end_is_tolerated(self):
        self.client.send_line(json.dumps(HELLO) + "\r\n")
        self.assertEqual(self.client.read()["type"], "welcome")

    def test_stop_before_start_is_answered(self):
        self.client.ask(HELLO)
        self.assertEqual(self.client.ask({"type": "stop", "seq": 1}), {"type": "stopped", "seq": 1})

    def test_another_protocol_version_is_refused_and_the_session_goes_on(self):
        reply = self.client.ask(dict(HELLO, protocol=2))
        self.assertEqual((reply["type"], reply["seq"]), ("error", 0))
        self.assertIn("protocol 2", reply["message"])
        self.assertEqual(self.client.ask(dict(HELLO, seq=1))["type"], "welcome")


class Refusals(Served):
    """Requests the arm refuses: answered with an error, the session goes on."""

    def test_a_start_inside_the_environment(self):
        self.client.ask(HELLO)
        reply = self.client.ask({"type": "start", "seq": 1, "pose": [0.0, 0.0, -3.0, 0.0, 0.0, 0.0, 1.0]})
        self.assertEqual((reply["type"], reply["seq"]), ("error", 1))
        self.assertIn("into the environment", reply["message"])
        good = self.client.ask({"type": "start", "seq": 2, "pose": [0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 1.0]})
        self.assertEqual(good["type"], "measurement")

    def test_axes_that_are_not_orthonormal(self):
        self.greet_and_start()
        skewed = [[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        reply = self.client.ask(wire_command(2, axes=skewed))
        self.assertEqual((reply["type"], reply["seq"]), ("error", 2))
        self.assertIn("not orthonormal", reply["message"])
        self.assertEqual(self.client.ask(wire_command(3))["type"], "measurement")


class Faults(Served):
    """Lines that are not requests, and requests out of place: an error, then the arm closes."""

    def test_a_line_that_is_not_json(self):
        self.client.send_line("this is not json")
        self.assert_error_ends_session(self.client.read(), None, "cannot read the request")
        self.assertIn("cannot read the request", self.session_line())

    def test_numbers_json_does_not_have(self):
        for text in (
            '{"type":"hello","seq":0,"protocol":NaN,"client":"x"}',
            '{"type":"hello","seq":0,"protocol":1e999,"client":"x"}',
        ):
            with self.subTest(text=text):
                self.client.send_line(text)
                self.assert_error_ends_session(self.client.read(), None, "cannot read the request")
                self.client.close()
                self.thread.join(timeout=10)
                self.setUp()

    def test_an_unknown_type_keeps_its_seq(self):
        self.client.ask(HELLO)
        self.assert_error_ends_session(self.client.ask({"type": "jump", "seq": 1}), 1, "unknown `type`")

    def test_a_command_missing_a_field(self):
        self.greet_and_start()
        bad = wire_command(2)
        del bad["precise"]
        self.assert_error_ends_session(self.client.ask(bad), 2, "`precise`")

    def test_a_set_point_of_an_unknown_kind(self):
        self.greet_and_start()
        bad = wire_command(2, linear=[{"speed": 1.0}, {"velocity": 0.0}, {"velocity": 0.0}])
        self.assert_error_ends_session(self.client.ask(bad), 2, "`linear`")

    def test_requests_before_hello(self):
        self.assert_error_ends_session(self.client.ask({"type": "start", "seq": 0}), 0, "before `hello`")

    def test_motion_before_start(self):
        self.client.ask(HELLO)
        self.assert_error_ends_session(self.client.ask(wire_command(1)), 1, "before `start`")

    def test_a_second_start(self):
        self.greet_and_start()
        self.assert_error_ends_session(self.client.ask({"type": "start", "seq": 2}), 2, "second `start`")

    def test_a_second_hello(self):
        self.client.ask(HELLO)
        self.assert_error_ends_session(self.client.ask(dict(HELLO, seq=1)), 1, "second `hello`")

    def test_a_seq_that_is_not_a_number(self):
        self.assert_error_ends_session(self.client.ask(dict(HELLO, seq="0")), None, "`seq`")

    def test_a_line_longer_than_a_mebibyte(self):
        self.client.send_line(b"{" + b" " * (1 << 20) + b"}")
        self.assert_error_ends_session(self.client.read(), None, "longer than 1048576 bytes")

    def test_a_line_that_is_not_utf8(self):
        self.client.send_line(b'{"type":"hello","seq":0,"client":"\xff"}')
        self.assert_error_ends_session(self.client.read(), None, "UTF-8")


class Stopping(Served):
    station_factory = RecordingStation
    watchdog = 0.05

    def test_the_arm_is_stopped_when_the_client_goes_away(self):
        self.client.ask(HELLO)
        self.client.ask({"type": "start", "seq": 1})
        self.client.ask(wire_command(2))
        line = self.session_line()
        self.assertIn("the client closed the connection", line)
        self.assertEqual(self.station.arm.calls[-1], "stop")

    def test_the_watchdog_stops_the_arm_when_commands_stop_coming(self):
        self.client.ask(HELLO)
        self.client.ask({"type": "start", "seq": 1})
        self.client.ask(wire_command(2))
        time.sleep(0.2)
        self.assertEqual(self.station.arm.calls, ["start", "command", "stop"])
        # It stops the arm once, then waits: the client may still come back.
        time.sleep(0.1)
        self.assertEqual(self.station.arm.calls.count("stop"), 1)
        self.assertEqual(self.client.ask(wire_command(3))["type"], "measurement")
        self.assertIn("the watchdog stopped the arm 1 times", self.session_line())

    def test_the_watchdog_waits_while_the_arm_is_not_moving(self):
        self.client.ask(HELLO)
        self.client.ask({"type": "start", "seq": 1})
        time.sleep(0.15)
        self.client.ask(wire_command(2))
        self.client.ask({"type": "stop", "seq": 3})
        time.sleep(0.15)
        self.assertEqual(self.station.arm.calls, ["start", "command", "stop"])


if __name__ == "__main__":
    unittest.main()
