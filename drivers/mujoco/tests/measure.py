"""The figures README.md quotes: penetration, creep and force noise under the default settings,
and the time per 1 ms command. Not a test (it asserts nothing); run it with the driver's
Python from anywhere:

    drivers/mujoco/.venv/bin/python drivers/mujoco/tests/measure.py
"""

import math
import platform
import socket
import statistics
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import support  # noqa: E402
import worlds  # noqa: E402
from apo_mujoco import spatial  # noqa: E402
from apo_mujoco.model import PhysicsSettings, penetration_bound  # noqa: E402
from apo_mujoco.server import serve  # noqa: E402
from support import MM, command, force, position_mm, run, started_arm, velocity, wire_command  # noqa: E402


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def penetration():
    centred = [worlds.box([-10, -10, -10], [10, 10, 10])]
    corner = np.array([-1.0, -1.0, -1.0]) / math.sqrt(3)
    axis = np.cross(corner, [0.0, 0.0, -1.0])
    poses = {
        "face": (spatial.IDENTITY, 10.0),
        "edge": (spatial.from_rotation_vector(np.array([math.pi / 4, 0.0, 0.0])), 10.0 * math.sqrt(2)),
        "corner": (spatial.from_rotation_vector(axis / np.linalg.norm(axis) * math.acos(-corner[2])), 10.0 * math.sqrt(3)),
    }
    print("penetration of a 20 mm cube pressed onto a table (mm):")
    for name, (rotation, height) in poses.items():
        depths = []
        for push in (5.0, 30.0):
            arm = started_arm(worlds.world(worlds.TABLE, centred, start=[0, 0, height + 0.5, *rotation]))
            run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-push))), 1200)
            depths.append(arm.penetration() / MM)
        print(f"  {name:6s}  5 N: {depths[0]:.4f}   30 N: {depths[1]:.4f}")
    print(f"  stated bound at 30 N (the welcome's accuracy.position): {penetration_bound(PhysicsSettings()) / MM:.4f}")


def creep_and_noise():
    mu, theta = 0.3, math.atan(0.9 * 0.3)
    incline = [worlds.box([-100, -100, -10], [100, 100, 0], rotation=worlds.rotation_about_y(theta))]
    tilt = [0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]
    arm = started_arm(worlds.world(incline, worlds.CUBE, start=[0, 0, 0, *tilt], friction=mu))
    measured = run(arm, command(linear=(force(0.0), force(0.0), force(-5.0))), 1200)
    creep = np.linalg.norm(position_mm(measured[-1]) - position_mm(measured[199])) / 1.0
    print(f"creep of a box stuck at 90 % of its friction limit (mu 0.3, 5 N): {creep * 1e3:.1f} um/s")
    arm = started_arm(worlds.box_on_table(height=0.5, friction=mu))
    run(arm, command(linear=(velocity(0.0), velocity(0.0), force(-5.0))), 600)
    measured = run(arm, command(linear=(velocity(10.0), velocity(0.0), force(-5.0))), 1000)
    forces = np.array([m.wrench[:3] for m in measured[-500:]])
    print(f"sliding at 10 mm/s under 5 N (mu 0.3): force {np.round(forces.mean(axis=0), 4)} N, std {forces.std(axis=0).max():.2g} N")


def timed(arm, cmd, periods=2000):
    run(arm, cmd, 200)
    times = []
    for _ in range(periods):
        start = time.perf_counter()
        arm.command(cmd)
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e6


def timing():
    print("median time per 1 ms command in the engine (us):")
    free = started_arm(worlds.box_on_table(height=50.0))
    print(f"  box in free motion:          {timed(free, command(linear=(velocity(10.0), velocity(0.0), velocity(0.0)))):6.0f}")
    pressed = started_arm(worlds.box_on_table(height=0.0))
    sliding = command(linear=(velocity(10.0), velocity(0.0), force(-5.0)))
    print(f"  box sliding on the table:    {timed(pressed, sliding):6.0f}")
    turning = command(linear=(velocity(10.0), velocity(0.0), force(-5.0)), angular=(velocity(0.0), velocity(0.0), support.turning(0.2)))
    print(f"  box sliding and turning:     {timed(started_arm(worlds.box_on_table(height=0.0)), turning):6.0f}")
    document = worlds.t_peg_over_u_block()
    document["start"] = [0, 10, 0, 0, 0, 0, 1]
    seated = support.station(document, clearance=0.2).open_arm()
    seated.start(None)
    print(f"  T-peg seated in the U-block: {timed(seated, command(linear=(velocity(0.0), force(-5.0), velocity(0.0)))):6.0f}")
    # Over loopback TCP, the server in a thread, a client as apo is one.
    listener = socket.create_server(("127.0.0.1", 0))
    station = support.station(worlds.box_on_table(height=0.0), report_contacts=False)
    thread = threading.Thread(target=serve, args=(listener, station, None, True, lambda line: None), daemon=True)
    thread.start()
    client = support.Client(listener.getsockname()[1])
    client.ask({"type": "hello", "seq": 0, "protocol": 1, "client": "measure"})
    client.ask({"type": "start", "seq": 1})
    slide = [{"velocity": 10.0}, {"velocity": 0.0}, {"force": -5.0}]
    times = []
    for seq in range(2, 2202):
        start = time.perf_counter()
        client.ask(wire_command(seq, linear=slide))
        times.append(time.perf_counter() - start)
    client.close()
    thread.join()
    print(f"median round trip of a command over loopback, box sliding (us): {statistics.median(times[200:]) * 1e6:.0f}")


if __name__ == "__main__":
    print(f"CPU: {cpu()}; Python {platform.python_version()}")
    penetration()
    creep_and_noise()
    timing()
