"""The MuJoCo model of a world: the MJCF text, its compiled model, and what the arm needs to
find in it (the held body, which geoms belong to which object, the held body's mass matrix).

Units are SI (m, kg, s), converted from the world file's millimetres here. The environment is
static geoms of the world body, the held object a free body; every convex piece is a mesh geom
(MuJoCo collides a mesh as its convex hull, which for a convex piece is the piece). Collision
filtering lets the held geoms touch only the environment's. Gravity is off: the protocol's wrench
excludes gravity (a real driver subtracts it), so the simulated part has none to subtract.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from .world import World
from .wrist import mass_matrix_about_origin

HELD_BODY = "held"

#: Collision bits: a held geom (contype 1) meets a geom with conaffinity 1, the environment's;
#: environment geoms have contype 0, so they never test against each other, nor held against held.
HELD_CONTYPE, HELD_CONAFFINITY = 1, 0
ENVIRONMENT_CONTYPE, ENVIRONMENT_CONAFFINITY = 0, 1


@dataclass(frozen=True)
class PhysicsSettings:
    """The engine's settings, SI units."""

    #: s: the control period (one ``command``).
    period: float = 0.001
    #: Engine steps per control period.
    substeps: int = 4
    #: kg: the held object's mass (its inertia follows from its pieces at uniform density).
    mass: float = 0.05
    #: Coulomb friction coefficient.
    friction: float = 0.3
    #: s: the contacts' time constant (MuJoCo ``solref[0]``); at least two time steps.
    contact_timeconst: float = 0.0005
    #: The contacts' damping ratio (``solref[1]``).
    contact_dampratio: float = 1.0
    #: The contacts' impedance at first touch (MuJoCo ``solimp[0]``), in (0, 1).
    contact_impedance_min: float = 0.1
    #: The contacts' impedance from ``contact_width`` deep on (``solimp[1]``): nearer 1, stiffer.
    contact_impedance_max: float = 0.99
    #: m: the penetration over which the impedance rises from min to max (``solimp[2]``).
    contact_width: float = 1e-5
    #: The ratio of friction to normal constraint stiffness (elliptic cones): higher, less creep.
    impratio: float = 100.0
    #: The constraint solver's iteration limit per step.
    solver_iterations: int = 100

    @property
    def timestep(self) -> float:
        return self.period / self.substeps


@dataclass(frozen=True)
class Scene:
    """A compiled world."""

    mjcf: str
    model: mujoco.MjModel
    held_body: int
    held_geoms: frozenset[int]
    environment_geoms: frozenset[int]
    #: The held object's 6x6 mass matrix about its origin, its own axes (SI).
    mass_matrix: np.ndarray
    settings: PhysicsSettings


class ModelError(Exception):
    """MuJoCo refused the model built from the world."""


def mjcf(world: World, settings: PhysicsSettings) -> str:
    """The MJCF text of ``world``."""
    s = settings
    # Uniform density: the held mass is shared out among the pieces by volume.
    volumes = [piece.volume() for piece in world.held.pieces]
    total = sum(volumes)
    # A contact's impedance rises smoothly from min at first touch to max at contact_width deep:
    # with a stiff contact from the first touch on, a box sliding under friction rocks on its
    # edges at the contacts' own frequency (its contacts appear and vanish every few steps),
    # and the measured force chatters by a large fraction of the push.
    contact = (
        f'condim="3" friction="{_number(s.friction)} 0 0" margin="0" '
        f'solref="{_number(s.contact_timeconst)} {_number(s.contact_dampratio)}" '
        f'solimp="{_number(s.contact_impedance_min)} {_number(s.contact_impedance_max)} '
        f'{_number(s.contact_width)} 0.5 2"'
    )
    assets, environment, held = [], [], []
    for prefix, body, out in (("environment", world.environment, environment), ("held", world.held, held)):
        for i, piece in enumerate(body.pieces):
            name = f"{prefix}_{i}"
            vertices = " ".join(_number(x) for x in (piece.vertices * 1e-3).ravel())
            assets.append(f'    <mesh name="{name}" vertex="{vertices}"/>')
            if prefix == "held":
                mass = s.mass * volumes[i] / total
                out.append(f'      <geom name="{name}" class="held" mesh="{name}" mass="{_number(mass)}"/>')
            else:
                out.append(f'    <geom name="{name}" class="environment" mesh="{name}"/>')
    return "\n".join(
        [
            f"<mujoco model={quoteattr(world.environment.name + ' / ' + world.held.name)}>",
            '  <compiler angle="radian"/>',
            # Euler with gravity off; elliptic cones so that friction is the Coulomb cone itself;
            # the engine's auto-reset is off so that a diverging simulation is reported, not hidden.
            f'  <option timestep="{_number(s.timestep)}" gravity="0 0 0" cone="elliptic" '
            f'impratio="{_number(s.impratio)}" integrator="Euler" iterations="{s.solver_iterations}">',
            '    <flag multiccd="enable" autoreset="disable"/>',
            "  </option>",
            "  <default>",
            f'    <default class="held"><geom type="mesh" contype="{HELD_CONTYPE}" '
            f'conaffinity="{HELD_CONAFFINITY}" {contact}/></default>',
            f'    <default class="environment"><geom type="mesh" contype="{ENVIRONMENT_CONTYPE}" '
            f'conaffinity="{ENVIRONMENT_CONAFFINITY}" {contact}/></default>',
            "  </default>",
            "  <asset>",
            *assets,
            "  </asset>",
            "  <worldbody>",
            *environment,
            f'    <body name="{HELD_BODY}">',
            '      <freejoint name="held"/>',
            *held,
            "    </body>",
            "  </worldbody>",
            "</mujoco>",
            "",
        ]
    )


def _number(x) -> str:
    """The shortest decimal that reads back to ``x`` (numpy scalars included)."""
    return repr(float(x))


def build(world: World, settings: PhysicsSettings) -> Scene:
    """Compiles ``world``; raises :class:`ModelError` when MuJoCo refuses it."""
    text = mjcf(world, settings)
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as error:
        raise ModelError(f"MuJoCo refused the model: {' '.join(str(error).split())}") from None
    held_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HELD_BODY)
    held_geoms = frozenset(int(g) for g in np.flatnonzero(model.geom_bodyid == held_body))
    environment_geoms = frozenset(int(g) for g in np.flatnonzero(model.geom_bodyid == 0))
    # MuJoCo keeps the inertia as principal moments in a frame iquat (w, x, y, z) at ipos.
    principal = np.zeros(9)
    mujoco.mju_quat2Mat(principal, model.body_iquat[held_body])
    principal = principal.reshape(3, 3)
    inertia = principal @ np.diag(model.body_inertia[held_body]) @ principal.T
    mass_matrix = mass_matrix_about_origin(
        float(model.body_mass[held_body]), model.body_ipos[held_body].copy(), inertia
    )
    return Scene(
        mjcf=text,
        model=model,
        held_body=held_body,
        held_geoms=held_geoms,
        environment_geoms=environment_geoms,
        mass_matrix=mass_matrix,
        settings=settings,
    )


#: N: the push the welcome's position accuracy is stated for (apo's contact forces are a few N).
ACCURACY_FORCE = 30.0
#: N: the measured wrench's noise as stated in the welcome. In steady contact (pressing,
#: sliding) the tests measure well under 0.01 N; a new contact's first milliseconds carry the
#: object's inertia, hence the margin.
FORCE_NOISE = 0.05


def penetration_bound(settings: PhysicsSettings, force: float = ACCURACY_FORCE) -> float:
    """m: how deep a contact carrying ``force`` rests, at most. A contact's impedance reaches
    its maximum ``d`` at ``contact_width`` deep; beyond, MuJoCo's soft contact rests where
    ``d k r = (1 - d) a``, with ``k = 1 / (d^2 tc^2 zeta^2)`` and ``a`` the acceleration the
    force would give the contact point unopposed. A corner of a compact part moves up to about
    four times as easily as its centre of mass (its rotation adds to its translation), so
    ``a = 4 force / mass``."""
    d = settings.contact_impedance_max
    stiffness = 1.0 / (d * d * settings.contact_timeconst**2 * settings.contact_dampratio**2)
    acceleration = 4.0 * force / settings.mass
    return settings.contact_width + (1.0 - d) / d * acceleration / stiffness


def accuracy(world: World, settings: PhysicsSettings) -> dict:
    """The welcome's ``accuracy``: how far the measured pose may be from the rigid geometry's
    truth (the contacts' penetration, mm, and the tilt it allows across the held part's
    smallest extent, rad) and the measured wrench's noise (N)."""
    position = penetration_bound(settings)
    corners = np.vstack([piece.vertices for piece in world.held.pieces]) * 1e-3
    extent = float(np.min(corners.max(axis=0) - corners.min(axis=0)))
    return {"position": position * 1e3, "angle": position / extent, "force": FORCE_NOISE}
