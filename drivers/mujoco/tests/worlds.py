"""World documents for the tests, made of boxes (as the world file describes them)."""

from __future__ import annotations

import copy
import itertools
import math

import numpy as np

FACES = [(-1, 0), (1, 0), (-1, 1), (1, 1), (-1, 2), (1, 2)]


def box(lo, hi, internal=(), rotation=None):
    """A box piece from corner ``lo`` to ``hi`` (mm); ``internal`` lists faces (as
    ``"+x"``, ``"-z"``, ...) that are cuts between pieces; ``rotation`` (3x3) turns the box
    about the frame's origin."""
    rotation = np.eye(3) if rotation is None else np.asarray(rotation)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = [rotation @ np.array(c) for c in itertools.product(*zip(lo, hi))]
    planes, outer = [], []
    for sign, axis in FACES:
        normal = np.zeros(3)
        normal[axis] = sign
        d = sign * (hi[axis] if sign > 0 else lo[axis])
        normal = rotation @ normal
        planes.append([*normal.tolist(), float(d)])
        outer.append(f"{'+' if sign > 0 else '-'}{'xyz'[axis]}" not in internal)
    return {"vertices": [c.tolist() for c in corners], "planes": planes, "outer": outer}


def rotation_about_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def world(environment, held, start=None, friction=None, names=("table", "box")):
    """A world document; its pieces are copies, so a test may spoil them."""
    environment, held = copy.deepcopy(environment), copy.deepcopy(held)
    document = {
        "format": "apo-world",
        "version": 1,
        "units": "mm",
        "environment": {"name": names[0], "pieces": environment},
        "held": {"name": names[1], "pieces": held},
    }
    if start is not None:
        document["start"] = list(start)
    if friction is not None:
        document["friction"] = friction
    return document


#: A 200 x 200 x 10 mm table whose top is z = 0.
TABLE = [box([-100, -100, -10], [100, 100, 0])]
#: A 20 mm cube with its frame at the centre of its bottom face.
CUBE = [box([-10, -10, 0], [10, 10, 20])]


def box_on_table(height=0.0, friction=None):
    return world(TABLE, CUBE, start=[0, 0, height, 0, 0, 0, 1], friction=friction)


#: The T-peg of apo's t-slot example (mm): a 35 x 70 x 35 stem under a 70 x 18 x 35 head, +y up.
T_PEG = [
    box([-17.5, -35, -17.5], [17.5, 35, 17.5], internal=("+y",)),
    box([-35, 35, -17.5], [35, 53, 17.5]),
]
#: The U-block of apo's t-slot example: two towers on a base, a 35 mm slot between them.
U_BLOCK = [
    box([-70, -53, -17.5], [70, -35, 17.5]),
    box([-52.5, -35, -17.5], [-17.5, 35, 17.5], internal=("-y",)),
    box([17.5, -35, -17.5], [52.5, 35, 17.5], internal=("-y",)),
]


def t_peg_over_u_block(friction=None):
    """The T-peg 10 mm above the slot's towers."""
    return world(U_BLOCK, T_PEG, start=[0, 80, 0, 0, 0, 0, 1], friction=friction, names=("U-block", "T-peg"))
