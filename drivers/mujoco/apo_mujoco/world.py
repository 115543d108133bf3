"""The world file: reading and checking it, and the held part's clearance.

A world file (JSON, ``"format": "apo-world"``, version 1, millimetres) gives the two objects of a
task as unions of convex pieces, each piece both as its corner vertices and as the half-spaces
``n . x <= d`` that bound it, with a flag per plane saying whether it lies on the object's outer
surface or is an internal cut between pieces. This module owns everything that is done to that
geometry before the physics sees it: the checks (every fault is a :class:`WorldError` naming the
field), the clearance (the held part's outer planes moved inwards and its internal cuts outwards,
its vertices recomputed from the planes) and the pieces' volumes (the held body's mass is shared out by volume).

Lengths here stay in millimetres, as in the file; the model builder converts to metres.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .spatial import normalised_pose

FORMAT = "apo-world"
VERSION = 1

#: mm: how far outside one of its planes a piece's vertex may lie (rounding in the writer).
PLANE_TOLERANCE = 1e-5
#: mm: vertices recomputed from the planes closer than this are one vertex.
VERTEX_MERGE = 1e-6
#: A plane normal whose length is off 1 by more than this is refused; closer, it is normalised.
NORMAL_TOLERANCE = 1e-3
#: mm^3: a piece with less volume than this is degenerate (flat or empty).
MIN_VOLUME = 1e-6


class WorldError(Exception):
    """A world file that cannot be used; the message names the field and says why."""


@dataclass(frozen=True)
class Piece:
    """One convex piece of an object, in the object's frame (mm).

    ``planes`` is an (n, 4) array of rows ``(nx, ny, nz, d)`` with unit outward normals,
    ``outer`` says per plane whether it lies (at least partly) on the object's outer surface,
    ``vertices`` is an (m, 3) array of the piece's corners.
    """

    vertices: np.ndarray
    planes: np.ndarray
    outer: tuple[bool, ...]

    def volume(self) -> float:
        """mm^3: the sum over faces of face area x distance from an interior point / 3."""
        centre = self.vertices.mean(axis=0)
        total = 0.0
        for normal, d in zip(self.planes[:, :3], self.planes[:, 3]):
            on_face = self.vertices[np.abs(self.vertices @ normal - d) <= PLANE_TOLERANCE * 10]
            if len(on_face) < 3:
                continue  # a plane that only touches an edge or a corner bounds no face
            total += _polygon_area(on_face, normal) * (d - normal @ centre) / 3.0
        return total

    def shrunk(self, clearance: float) -> Piece:
        """The piece with every outer plane moved inwards by ``clearance / 2`` and every internal
        cut outwards by as much (so that neighbouring pieces still meet where an outer plane of
        one covers a cut of the other), its vertices recomputed as the corners of the planes."""
        offset = np.array([clearance / 2.0 if outer else -clearance / 2.0 for outer in self.outer])
        planes = self.planes.copy()
        planes[:, 3] -= offset
        return replace(self, planes=planes, vertices=vertices_of(planes))


@dataclass(frozen=True)
class Body:
    """An object of the task: a name and the convex pieces whose union it is."""

    name: str
    pieces: tuple[Piece, ...]

    def volume(self) -> float:
        return sum(piece.volume() for piece in self.pieces)


@dataclass(frozen=True)
class World:
    """A checked world file. ``start`` is the held object's pose in the environment frame,
    ``[x, y, z (mm), qx, qy, qz, qw]`` with a unit quaternion, or ``None``."""

    environment: Body
    held: Body
    start: tuple[float, ...] | None
    friction: float | None

    def with_clearance(self, clearance: float) -> World:
        """The world with the held part ``clearance`` mm smaller across every outer face."""
        if clearance == 0.0:
            return self
        pieces = []
        for index, piece in enumerate(self.held.pieces):
            shrunk = piece.shrunk(clearance)
            if len(shrunk.vertices) < 4 or shrunk.volume() < MIN_VOLUME:
                raise WorldError(
                    f"held.pieces[{index}]: a clearance of {clearance} mm leaves nothing of it"
                )
            pieces.append(shrunk)
        return replace(self, held=replace(self.held, pieces=tuple(pieces)))


def vertices_of(planes: np.ndarray) -> np.ndarray:
    """The corners of the convex region ``{x : n . x <= d for every plane}``: every point where
    three planes with independent normals meet that lies inside all the others, deduplicated."""
    normals, offsets = planes[:, :3], planes[:, 3]
    corners = []
    for triple in itertools.combinations(range(len(planes)), 3):
        rows = list(triple)
        matrix = normals[rows]
        # Near-parallel triples meet far away or nowhere; they make no corner.
        if abs(np.linalg.det(matrix)) < 1e-9:
            continue
        point = np.linalg.solve(matrix, offsets[rows])
        if np.all(normals @ point <= offsets + PLANE_TOLERANCE):
            corners.append(point)
    unique: list[np.ndarray] = []
    for point in corners:
        if all(np.linalg.norm(point - kept) > VERTEX_MERGE for kept in unique):
            unique.append(point)
    return np.array(unique).reshape(-1, 3)


def _polygon_area(points: np.ndarray, normal: np.ndarray) -> float:
    """The area of the convex polygon through ``points`` (in any order) in the plane of
    ``normal``: sort them by angle about their centroid, then sum a fan of triangles."""
    centre = points.mean(axis=0)
    # Two axes spanning the plane.
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    relative = points - centre
    ordered = relative[np.argsort(np.arctan2(relative @ v, relative @ u))]
    following = np.roll(ordered, -1, axis=0)
    return float(0.5 * np.sum(np.cross(ordered, following) @ normal))


def load(path: str | Path) -> World:
    """Reads and checks the world file at ``path``; raises :class:`WorldError` (whose message
    does not repeat the path) for a missing or unreadable file and for any content fault."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldError("no such file") from None
    except IsADirectoryError:
        raise WorldError("is a directory, not a world file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise WorldError(f"cannot read it: {error}") from None
    return parse(text)


def parse(text: str) -> World:
    """Checks the text of a world file; raises :class:`WorldError`."""
    try:
        document = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as error:
        raise WorldError(f"not JSON: {error.msg} at line {error.lineno} column {error.colno}") from None
    except ValueError as error:  # a NaN or an infinity
        raise WorldError(str(error)) from None
    return from_document(document)


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"`{name}` is not a number a world file may contain")


def from_document(document: Any) -> World:
    """Checks a decoded world document; raises :class:`WorldError`."""
    if not isinstance(document, dict):
        raise WorldError("the top level must be a JSON object")
    if document.get("format") != FORMAT:
        raise WorldError(f"`format` must be \"{FORMAT}\", not {json.dumps(document.get('format'))}")
    version = document.get("version")
    if version != VERSION or isinstance(version, bool):
        raise WorldError(f"`version` {json.dumps(version)} is not supported; this driver reads {VERSION}")
    if document.get("units") != "mm":
        raise WorldError(f"`units` must be \"mm\", not {json.dumps(document.get('units'))}")
    environment = _body(document.get("environment"), "environment")
    held = _body(document.get("held"), "held")
    start = None
    if document.get("start") is not None:
        start = _pose(document["start"], "start")
    friction = None
    if document.get("friction") is not None:
        friction = _number(document["friction"], "friction")
        if friction < 0.0:
            raise WorldError(f"friction: {friction} is negative")
    return World(environment=environment, held=held, start=start, friction=friction)


def _body(value: Any, where: str) -> Body:
    if not isinstance(value, dict):
        raise WorldError(f"{where}: expected an object with `pieces`")
    name = value.get("name", where)
    if not isinstance(name, str):
        raise WorldError(f"{where}.name: expected a string")
    pieces = value.get("pieces")
    if not isinstance(pieces, list) or not pieces:
        raise WorldError(f"{where}.pieces: expected a non-empty list of pieces")
    return Body(name=name, pieces=tuple(_piece(p, f"{where}.pieces[{i}]") for i, p in enumerate(pieces)))


def _piece(value: Any, where: str) -> Piece:
    if not isinstance(value, dict):
        raise WorldError(f"{where}: expected an object with `vertices`, `planes` and `outer`")
    vertices = _rows(value.get("vertices"), 3, f"{where}.vertices")
    planes = _rows(value.get("planes"), 4, f"{where}.planes")
    if len(vertices) < 4:
        raise WorldError(f"{where}.vertices: a solid piece has at least 4 corners, not {len(vertices)}")
    if len(planes) < 4:
        raise WorldError(f"{where}.planes: a bounded piece has at least 4 planes, not {len(planes)}")
    for i, plane in enumerate(planes):
        length = float(np.linalg.norm(plane[:3]))
        if abs(length - 1.0) > NORMAL_TOLERANCE:
            raise WorldError(f"{where}.planes[{i}]: the normal has length {length:g}, not 1")
        planes[i] = plane / length
    outer = value.get("outer")
    if not isinstance(outer, list) or not all(isinstance(flag, bool) for flag in outer):
        raise WorldError(f"{where}.outer: expected a list of true/false, one per plane")
    if len(outer) != len(planes):
        raise WorldError(f"{where}.outer: {len(outer)} flags for {len(planes)} planes")
    # Every corner must lie inside every plane: otherwise the two descriptions disagree.
    excess = vertices @ planes[:, :3].T - planes[:, 3]
    worst = np.unravel_index(np.argmax(excess), excess.shape)
    if excess[worst] > PLANE_TOLERANCE:
        raise WorldError(
            f"{where}: vertices[{worst[0]}] lies {excess[worst]:.3g} mm outside planes[{worst[1]}]"
        )
    piece = Piece(vertices=vertices, planes=planes, outer=tuple(outer))
    if piece.volume() < MIN_VOLUME:
        raise WorldError(f"{where}: the piece is flat (no volume)")
    return piece


def _rows(value: Any, width: int, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise WorldError(f"{where}: expected a list of {width}-number lists")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != width:
            raise WorldError(f"{where}[{i}]: expected {width} numbers")
        rows.append([_number(x, f"{where}[{i}]") for x in row])
    return np.array(rows, dtype=float).reshape(-1, width)


def _number(value: Any, where: str) -> float:
    # JSON true/false are Python ints; they are not numbers here.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WorldError(f"{where}: expected a number, not {json.dumps(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise WorldError(f"{where}: {value} is not a finite number")
    return number


def _pose(value: Any, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != 7:
        raise WorldError(f"{where}: expected [x, y, z, qx, qy, qz, qw]")
    pose = [_number(x, where) for x in value]
    return normalised_pose(pose, where, WorldError)
