"""The command line, run as people run it: ``python -m apo_mujoco``."""

import contextlib
import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import mujoco

import worlds
from support import Client, wire_command

EXAMPLES = Path(__file__).resolve().parent.parent / "worlds"
BOX = str(EXAMPLES / "box_on_table.json")


def driver(*args):
    """The driver as a process, from a directory of its own (nothing may depend on it)."""
    return subprocess.Popen(
        [sys.executable, "-m", "apo_mujoco", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tempfile.gettempdir(),
    )


@contextlib.contextmanager
def serving(*args):
    """The driver serving on a free port: (process, port); killed at the end if still there."""
    process = driver(*args, "--port", "0")
    try:
        first = process.stdout.readline()
        if not first.startswith("listening on "):
            raise AssertionError(f"the driver did not listen: {first!r} {process.stderr.read()!r}")
        yield process, first
    finally:
        process.kill()
        process.wait()
        process.stdout.close()
        process.stderr.close()


class Serving(unittest.TestCase):
    def test_once_serves_one_session_and_says_so(self):
        with serving("--world", BOX, "--once") as (process, first):
            self.assertRegex(first, r"^listening on 127\.0\.0\.1:\d+\n$")
            port = int(first.rsplit(":", 1)[1])
            client = Client(port)
            self.assertEqual(client.ask({"type": "hello", "seq": 0, "protocol": 1, "client": "test"})["type"], "welcome")
            started = client.ask({"type": "start", "seq": 1})
            # Measurements leave `contacts` out unless --contacts asks for them (as a real arm).
            self.assertNotIn("contacts", started)
            for seq in (2, 3, 4):
                self.assertEqual(client.ask(wire_command(seq))["seq"], seq)
            client.close()
            self.assertEqual(process.wait(timeout=30), 0)
            rest = process.stdout.read()
            self.assertRegex(rest, r"^session 1 \(127\.0\.0\.1:\d+\): 3 commands; the client closed the connection\n$")
            self.assertEqual(process.stderr.read(), "")

    def test_contacts_are_reported_when_asked_for(self):
        with serving("--world", BOX, "--once", "--contacts") as (process, first):
            port = int(first.rsplit(":", 1)[1])
            client = Client(port)
            client.ask({"type": "hello", "seq": 0, "protocol": 1, "client": "test"})
            self.assertEqual(client.ask({"type": "start", "seq": 1})["contacts"], 0)
            client.close()
            self.assertEqual(process.wait(timeout=30), 0)


class BadInput(unittest.TestCase):
    """Every bad input ends with one line on stderr naming the fault, and status 1."""

    def fails(self, *args, words=()):
        process = driver(*args)
        out, err = process.communicate(timeout=60)
        self.assertEqual(process.returncode, 1, err)
        self.assertEqual(out, "")
        self.assertNotIn("Traceback", err)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith("apo_mujoco: "), err)
        for word in words:
            self.assertIn(word, err)
        return err

    def write(self, text, name="world.json"):
        directory = tempfile.TemporaryDirectory()
        self.addCleanup(directory.cleanup)
        path = Path(directory.name) / name
        path.write_text(text)
        return str(path)

    def test_a_malformed_world_file_names_the_file(self):
        path = self.write('{"format": "apo-world", "version": 1,')
        self.fails("--world", path, words=(path, "not JSON"))

    def test_a_world_file_with_a_bad_field_names_the_field(self):
        document = worlds.box_on_table()
        document["held"]["pieces"][0]["planes"][0] = [1, 0, 0]
        path = self.write(json.dumps(document))
        self.fails("--world", path, words=(path, "held.pieces[0].planes[0]"))

    def test_a_missing_world_file(self):
        self.fails("--world", "/nonexistent/world.json", words=("/nonexistent/world.json", "no such file"))

    def test_a_directory_for_a_world_file(self):
        self.fails("--world", tempfile.gettempdir(), words=("directory",))

    def test_unknown_options_and_missing_world(self):
        self.fails("--world", BOX, "--wrist-stiffness", "3", words=("unrecognized arguments",))
        self.fails(words=("--world",))

    def test_numbers_that_are_not_numbers(self):
        self.fails("--world", BOX, "--friction", "nan", words=("--friction", "not a finite number"))
        self.fails("--world", BOX, "--clearance", "inf", words=("--clearance",))
        self.fails("--world", BOX, "--mass", "-5", words=("--mass",))
        self.fails("--world", BOX, "--substeps", "two", words=("--substeps",))
        self.fails("--world", BOX, "--port", "70000", words=("--port", "65535"))

    def test_engine_settings_that_cannot_work(self):
        self.fails("--world", BOX, "--substeps", "1", words=("time step", "--substeps"))
        self.fails("--world", BOX, "--contact-timeconst", "0.0004", words=("--contact-timeconst",))
        # A 0.05 g cube on a 2 N m/rad wrist swings at 25000 rad/s: too fast for 0.25 ms steps.
        self.fails("--world", BOX, "--mass", "0.05", words=("swings", "--substeps"))

    def test_a_port_that_cannot_be_had(self):
        self.fails("--world", BOX, "--host", "192.0.2.1", "--port", "0", words=("cannot listen on 192.0.2.1:0",))

    def test_a_clearance_larger_than_the_part(self):
        self.fails("--world", BOX, "--clearance", "30", words=(BOX, "leaves nothing"))


class SavedModel(unittest.TestCase):
    def test_the_saved_model_is_the_one_served(self):
        with tempfile.TemporaryDirectory() as directory:
            path = Path(directory) / "model.xml"
            with serving("--world", BOX, "--once", "--save-model", str(path)) as (process, first):
                port = int(first.rsplit(":", 1)[1])
                model = mujoco.MjModel.from_xml_path(str(path))
                self.assertEqual(model.ngeom, 2)
                self.assertAlmostEqual(float(model.body_mass[1]), 0.05)
                self.assertAlmostEqual(float(model.opt.timestep), 0.00025)
                Client(port).close()
                self.assertEqual(process.wait(timeout=30), 0)


if __name__ == "__main__":
    unittest.main()
