"""The command line: ``python -m apo_mujoco --world WORLD.json [options]``.

Reads and checks everything before it listens (the world file, the options, the compiled
model, the wrist's numerical stability), so that a bad input ends with one line naming what is
wrong and exit status 1, never with a traceback. Then it prints ``listening on HOST:PORT`` and
one line per finished session, like ``apo serve-sim``.
"""

from __future__ import annotations

import argparse
import math
import socket
import sys
from pathlib import Path

import numpy as np

from . import __version__
from .arm import Pose
from .engine import MAX_FREQUENCY_STEP, SimulatedStation
from .model import ModelError, PhysicsSettings, accuracy, build
from .server import serve
from .world import WorldError, load
from .wrist import Wrist, WristSettings

PROGRAM = "apo_mujoco"
DEFAULT_FRICTION = 0.3
#: mm/s -> m/s and the like.
MM = 1e-3


class UsageError(Exception):
    """A bad command line; the message names the option."""


class _Parser(argparse.ArgumentParser):
    # argparse prints the usage and exits with 2; one line and status 1 is this tool's rule.
    def error(self, message: str):
        raise UsageError(f"{message} (see --help)")


def _number(minimum: float | None = None, above: float | None = None, below: float | None = None):
    """An argparse type: a finite float within the bounds."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"{text} is below {minimum:g}")
        if above is not None and value <= above:
            raise argparse.ArgumentTypeError(f"{text} must be more than {above:g}")
        if below is not None and value >= below:
            raise argparse.ArgumentTypeError(f"{text} must be less than {below:g}")
        return value

    return parse


def _count(minimum: int, maximum: int | None = None):
    """An argparse type: a whole number within the bounds."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text} is below {minimum}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{text} is above {maximum}")
        return value

    return parse


#: The tunables of the physics: (option, settings, field, scale, type, metavar, help). The
#: default is the settings' own, shown in the option's unit (the field's SI value / scale).
TUNABLES = (
    ("--mass", "physics", "mass", 1e-3, _number(above=0.0), "G", "the held part's mass"),
    ("--stiffness", "wrist", "translational_stiffness", 1 / MM, _number(above=0.0), "N/MM", "translational wrist stiffness"),
    ("--rotational-stiffness", "wrist", "rotational_stiffness", 1.0, _number(above=0.0), "NM/RAD", "rotational wrist stiffness"),
    ("--damping-ratio", "wrist", "damping_ratio", 1.0, _number(minimum=0.0), "R", "wrist damping; 1: every mode critically damped"),
    ("--force-gain", "wrist", "force_gain", MM, _number(above=0.0), "MM/(N*S)", "admittance of force axes"),
    ("--torque-gain", "wrist", "torque_gain", 1.0, _number(above=0.0), "RAD/(NM*S)", "admittance of torque axes"),
    ("--max-force-speed", "wrist", "max_force_speed", MM, _number(above=0.0), "MM/S", "the fastest a force axis moves the hand"),
    ("--max-torque-speed", "wrist", "max_torque_speed", 1.0, _number(above=0.0), "RAD/S", "the fastest a torque axis turns the hand"),
    ("--period", "physics", "period", 1.0, _number(above=0.0), "S", "the control period"),
    ("--substeps", "physics", "substeps", 1, _count(1), "N", "engine steps per period (time step = period / N)"),
    ("--contact-timeconst", "physics", "contact_timeconst", 1.0, _number(above=0.0), "S", "contact time constant, at least 2 time steps (MuJoCo solref[0])"),
    ("--contact-dampratio", "physics", "contact_dampratio", 1.0, _number(above=0.0), "R", "contact damping ratio (solref[1])"),
    ("--contact-impedance-min", "physics", "contact_impedance_min", 1.0, _number(above=0.0, below=1.0), "D", "contact impedance at first touch (solimp[0])"),
    ("--contact-impedance-max", "physics", "contact_impedance_max", 1.0, _number(above=0.0, below=1.0), "D", "contact impedance from --contact-width deep on, nearer 1 stiffer (solimp[1])"),
    ("--contact-width", "physics", "contact_width", MM, _number(above=0.0), "MM", "penetration over which the impedance rises from min to max (solimp[2])"),
    ("--impratio", "physics", "impratio", 1.0, _number(minimum=1.0), "R", "friction-to-normal stiffness ratio; higher, less creep when sticking"),
    ("--solver-iterations", "physics", "solver_iterations", 1, _count(1), "N", "constraint solver iterations per step"),
)
DEFAULTS = {"physics": PhysicsSettings(), "wrist": WristSettings()}


def _default(settings: str, field: str, scale: float):
    value = getattr(DEFAULTS[settings], field)
    # Round away the unit conversion's last bits (0.05 / 1e-3 is 50.00000000000001).
    return value if isinstance(value, int) else float(f"{value / scale:.12g}")


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=f"python -m {PROGRAM}",
        description="A MuJoCo arm driver for apo's remote-arm protocol (version 1).",
        epilog="Defaults mirror apo's own simulator where it has the quantity (see README.md).",
    )
    p.add_argument("--version", action="version", version=f"apo-mujoco {__version__}")
    p.add_argument("--world", required=True, metavar="WORLD.json", help="the world file (required)")
    net = p.add_argument_group("serving")
    net.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    net.add_argument("--port", type=_count(0, 65535), default=7070, help="port; 0 lets the system pick (default 7070)")
    net.add_argument("--once", action="store_true", help="serve one session, then exit")
    net.add_argument(
        "--watchdog",
        type=_number(minimum=0.0),
        metavar="S",
        help="stop the arm when no request follows a command within S seconds; 0: never (default 10 periods)",
    )
    net.add_argument("--contacts", action="store_true", help="report `contacts` in measurements (default: left out)")
    scene = p.add_argument_group("scene")
    scene.add_argument(
        "--friction",
        type=_number(minimum=0.0),
        metavar="MU",
        help=f"Coulomb friction coefficient (default: the world file's, else {DEFAULT_FRICTION})",
    )
    scene.add_argument(
        "--clearance",
        type=_number(minimum=0.0),
        default=0.0,
        metavar="MM",
        help="make the held part MM smaller across every outer face, MM/2 per side (default 0)",
    )
    scene.add_argument(
        "--max-start-penetration",
        type=_number(minimum=0.0),
        default=1.0,
        metavar="MM",
        help="refuse a start pose deeper into the environment (default 1)",
    )
    scene.add_argument("--save-model", metavar="FILE.xml", help="also write the generated MuJoCo model (MJCF)")
    physics = p.add_argument_group("physics (the wrist's and controller's defaults are apo's simulator's)")
    for option, settings, field, scale, kind, metavar, text in TUNABLES:
        default = _default(settings, field, scale)
        physics.add_argument(option, type=kind, default=default, metavar=metavar, help=f"{text} (default {default:g})")
    return p


def _settings(args: argparse.Namespace, world_friction: float | None) -> tuple[PhysicsSettings, WristSettings]:
    values: dict[str, dict] = {"physics": {}, "wrist": {}}
    for option, settings, field, scale, _, _, _ in TUNABLES:
        value = getattr(args, option[2:].replace("-", "_"))
        values[settings][field] = value if isinstance(value, int) else value * scale
    friction = args.friction if args.friction is not None else world_friction
    physics = PhysicsSettings(friction=DEFAULT_FRICTION if friction is None else friction, **values["physics"])
    if physics.timestep > 0.0005:
        raise UsageError(
            f"--period / --substeps gives a time step of {physics.timestep:g} s; "
            "at most 0.0005 s keeps the contacts stiff (raise --substeps)"
        )
    # MuJoCo would silently stiffen a time constant below two steps; say so instead.
    if physics.contact_timeconst < 2 * physics.timestep * (1 - 1e-9):
        raise UsageError(
            f"--contact-timeconst {physics.contact_timeconst:g} s is below two time steps "
            f"({2 * physics.timestep:g} s); raise it or --substeps"
        )
    return physics, WristSettings(**values["wrist"])


def _station(args: argparse.Namespace) -> SimulatedStation:
    try:
        world = load(args.world).with_clearance(args.clearance)
    except WorldError as error:
        raise WorldError(f"{args.world}: {error}") from None
    physics, wrist_settings = _settings(args, world.friction)
    try:
        scene = build(world, physics)
    except ModelError as error:
        raise WorldError(f"{args.world}: {error}") from None
    wrist = Wrist(wrist_settings, scene.mass_matrix)
    fastest = float(wrist.frequencies.max())
    if fastest * physics.timestep > MAX_FREQUENCY_STEP:
        needed = math.ceil(fastest * physics.period / MAX_FREQUENCY_STEP)
        raise UsageError(
            f"the held part swings on the wrist at up to {fastest:.0f} rad/s, too fast for a time step of "
            f"{physics.timestep:g} s: use --substeps {needed} or more (or more --mass, or less stiffness)"
        )
    if args.save_model:
        try:
            Path(args.save_model).write_text(scene.mjcf, encoding="utf-8")
        except OSError as error:
            raise UsageError(f"--save-model {args.save_model}: {error.strerror}") from None
    start = None
    if world.start is not None:
        start = Pose(np.array(world.start[:3]) * MM, np.array(world.start[3:]))
    return SimulatedStation(
        name=f"apo-mujoco {args.world} ({world.held.name} in {world.environment.name})",
        scene=scene,
        wrist=wrist,
        default_start=start,
        max_start_penetration=args.max_start_penetration * MM,
        report_contacts=args.contacts,
        accuracy=accuracy(world, physics),
    )


def _listen(host: str, port: int) -> socket.socket:
    try:
        family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
        return socket.create_server(address[:2], family=family)
    except OSError as error:
        raise UsageError(f"cannot listen on {host}:{port}: {error.strerror or error}") from None


def _say(text: str) -> None:
    # A closed stdout does not stop the server.
    try:
        print(text, flush=True)
    except (OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    try:
        args = parser().parse_args(argv)
        station = _station(args)
        listener = _listen(args.host, args.port)
    except (UsageError, WorldError) as error:
        print(f"{PROGRAM}: {error}", file=sys.stderr)
        return 1
    host, port = listener.getsockname()[:2]
    _say(f"listening on [{host}]:{port}" if ":" in host else f"listening on {host}:{port}")
    watchdog = args.watchdog if args.watchdog is not None else 10 * args.period
    try:
        with listener:
            serve(listener, station, watchdog or None, args.once, _say)
    except KeyboardInterrupt:
        return 130
    return 0
