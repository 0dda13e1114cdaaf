"""Drillable workpiece materials: named SI parameters with the reasoning behind each value.

A :class:`DrillingMaterial` describes how a small twist drill (about 3 mm, Dremel-like
spindle) acts on the material; :mod:`telecoop_envs.physics.drilling_model` turns it into forces. The
feed law is the mechanistic one of drilling practice: above a thrust threshold (the
cutting lips bite instead of rubbing) the excess thrust sets the feed per revolution,
``F - F_resist = K_t * r * f_rev``, with ``K_t`` the specific thrust pressure of the material
(Pa) and ``r`` the bit radius; the feed rate is ``f_rev`` times the spindle speed.
Resistance grows with depth (chips packing in the flutes, flute friction).

The values below are calibrated once, physically, not per controller: small-drill
specific energies are far above the bulk values of the handbooks because the uncut chip
is only ~10 um thick (the size effect of cutting), so the ranges quoted are the ones for
hand-fed rotary tools (a Dremel in softwood feeds about 5-10 mm/s at 10 N, which is
what ``K_t = 1e8 Pa`` gives at 10,000 rpm).

Stiffness values are bounded by what the 1 ms explicit coupling of the drilling forces
can carry: a force law of stiffness ``k`` on a body of mass ``m`` is stable for
``sqrt(k/m) dt < 2``; the workpieces weigh 0.06-0.75 kg. The real contact of a steel bit
on wood (~1e6 N/m) is stiffer than the 2e5 N/m used; at 15 N the difference in
compression is 60 um, well below the millimetre-level results.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class WorkpieceGeometry:
    """Shape of the workpiece, a box on the table, in its own frame (origin at the centre).

    Attributes:
        size: full extents (x, y, z), m; the top face (+z) is the drilled face.
        density: bulk density of the solid (or of the wall, for a hollow box), kg/m^3.
        friction: Coulomb friction of its faces against the table and the pad (MuJoCo takes
            the larger of the two surfaces' values).
        wall_thickness: for a hollow box (carton), thickness of its walls, m; None for a
            solid block.
    """

    size: tuple[float, float, float]
    density: float
    friction: float
    wall_thickness: float | None = None

    def __post_init__(self) -> None:
        size = np.asarray(self.size, dtype=np.float64)
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0.0):
            raise ValueError(f"WorkpieceGeometry.size must be three positive lengths in m, got {self.size}")
        if not (np.isfinite(self.density) and self.density > 0.0):
            raise ValueError(f"WorkpieceGeometry.density must be > 0 kg/m^3, got {self.density}")
        if not (np.isfinite(self.friction) and self.friction > 0.0):
            raise ValueError(f"WorkpieceGeometry.friction must be > 0, got {self.friction}")
        if self.wall_thickness is not None and not (0.0 < self.wall_thickness < 0.5 * float(np.min(size))):
            raise ValueError(f"WorkpieceGeometry.wall_thickness must be in (0, half the smallest extent), got {self.wall_thickness}")

    @property
    def drillable_thickness(self) -> float:
        """Material under the top face along its normal, m (the top wall of a hollow box)."""
        return self.size[2] if self.wall_thickness is None else self.wall_thickness


@dataclass(frozen=True)
class DrillingMaterial:
    """How a drill bit acts on one material (all SI).

    Attributes:
        name: material name.
        geometry: the workpiece made of it.
        surface_stiffness: axial stiffness of the material under the bit tip or the hole
            bottom, N/m (for carton: the local deflection of the board before it tears).
        contact_damping_ratio: damping of that contact, as a ratio of critical for the
            workpiece's mass (keeps the explicit coupling stable by construction).
        thrust_threshold: axial thrust below which the lips rub instead of cutting, N.
        specific_thrust: ``K_t``, thrust per unit (bit radius x feed per revolution), Pa.
        flute_resistance: extra thrust needed per metre of depth (chip packing, flute
            friction), N/m.
        smear_resistance: extra thrust needed when the feed is slow (a thermoplastic
            softens and smears on the lips), N; 0 for materials that do not melt.
        smear_feed_rate: feed rate above which smearing fades (``exp(-v/v_s)``), m/s.
        rub_friction: Coulomb friction of the bit tip on the surface.
        walk_ratio: lateral walking force of a rubbing (not yet cutting) bit per unit
            thrust; its direction wanders (random, from the env's ``np_random``).
        walk_correlation_time: correlation time of the walking direction, s.
        runout_ratio: lateral force at spindle frequency per unit rubbing thrust (the
            bit's runout makes the rubbing force rotate with the spindle).
        hole_lateral_stiffness: stiffness of a fully guiding hole against lateral offset
            of the bit, N/m (bounded by the bit's own bending stiffness, ~7e4 N/m for a
            3.2 mm x 35 mm steel bit: 3EI/L^3).
        hole_guide_length: engaged length at which the hole guides fully, m (about 1.5
            bit diameters).
        hole_damping_ratio: damping of the lateral hole contact, ratio of critical.
        hole_friction: axial friction of the bit in the hole per unit lateral load.
        crush_strength: transverse crushing strength of the hole wall, Pa; the lateral
            force of the hole is capped at ``crush_strength x diameter x engaged length``.
        torque_ratio: drilling torque per (thrust x diameter), ``M = c F D``; 0.1-0.2 for
            twist drills.
    """

    name: str
    geometry: WorkpieceGeometry
    surface_stiffness: float
    contact_damping_ratio: float
    thrust_threshold: float
    specific_thrust: float
    flute_resistance: float
    smear_resistance: float
    smear_feed_rate: float
    rub_friction: float
    walk_ratio: float
    walk_correlation_time: float
    runout_ratio: float
    hole_lateral_stiffness: float
    hole_guide_length: float
    hole_damping_ratio: float
    hole_friction: float
    crush_strength: float
    torque_ratio: float

    def __post_init__(self) -> None:
        positive = (
            "surface_stiffness",
            "specific_thrust",
            "smear_feed_rate",
            "walk_correlation_time",
            "hole_lateral_stiffness",
            "hole_guide_length",
            "crush_strength",
        )
        for f in fields(self):
            if f.name in ("name", "geometry"):
                continue
            value = getattr(self, f.name)
            if not np.isfinite(value) or value < 0.0 or (f.name in positive and value == 0.0):
                kind = "> 0" if f.name in positive else ">= 0"
                raise ValueError(f"DrillingMaterial.{f.name} must be finite and {kind}, got {value}")


# Pine brick (the paper's wood): 150 x 200 x 50 mm, 500 kg/m^3 (0.75 kg).
WOOD = DrillingMaterial(
    name="wood",
    geometry=WorkpieceGeometry(size=(0.15, 0.20, 0.05), density=500.0, friction=0.4),  # pine on plywood
    surface_stiffness=2.0e5,  # bounded by the explicit coupling (module docstring)
    contact_damping_ratio=0.5,
    thrust_threshold=3.0,  # lips bite into softwood face grain at a few N (hand-drilling experience)
    specific_thrust=1.0e8,  # small-chip specific thrust of softwood, 50-150 MPa
    flute_resistance=150.0,  # chips packing: +1.5 N at 10 mm, +5 N at the 35 mm bit length
    smear_resistance=0.0,
    smear_feed_rate=1.0e-3,
    rub_friction=0.4,  # steel on dry wood 0.3-0.5
    walk_ratio=0.05,
    walk_correlation_time=0.05,
    runout_ratio=0.05,
    hole_lateral_stiffness=5.0e4,
    hole_guide_length=0.005,
    hole_damping_ratio=0.3,
    hole_friction=0.3,
    crush_strength=5.0e6,  # pine across the grain, 4-6 MPa
    torque_ratio=0.15,
)

# 3D-printed PLA plate: 150 x 200 x 30 mm, 40 % infill with solid shells, ~600 kg/m^3.
PLA = DrillingMaterial(
    name="pla",
    geometry=WorkpieceGeometry(size=(0.15, 0.20, 0.03), density=600.0, friction=0.35),  # PLA on plywood
    surface_stiffness=2.0e5,
    contact_damping_ratio=0.5,
    thrust_threshold=2.0,  # the shells are thin and cut easily once the lips bite
    specific_thrust=1.5e8,  # glassy thermoplastic, above softwood
    flute_resistance=250.0,  # softened chips stick in the flutes
    smear_resistance=3.0,  # PLA softens at 55-60 C: slow feed rubs, heats, and smears (+3 N when stalled)
    smear_feed_rate=3.0e-3,
    rub_friction=0.35,
    walk_ratio=0.08,  # the smooth printed skin lets the bit skate more than wood
    walk_correlation_time=0.05,
    runout_ratio=0.05,
    hole_lateral_stiffness=6.0e4,
    hole_guide_length=0.005,
    hole_damping_ratio=0.3,
    hole_friction=0.3,
    crush_strength=2.0e7,  # printed PLA in compression, 20-50 MPa at this infill
    torque_ratio=0.15,
)

# Corrugated-board box: 150 x 200 x 100 mm, 3 mm walls of ~150 kg/m^3 board (0.06 kg).
CARTON = DrillingMaterial(
    name="carton",
    geometry=WorkpieceGeometry(size=(0.15, 0.20, 0.10), density=150.0, friction=0.4, wall_thickness=0.003),
    surface_stiffness=2.0e3,  # the board dents ~2 mm under 4 N before the liner tears
    contact_damping_ratio=2.0,  # crushing board is lossy (plastic); still stable: 2 zeta omega dt = 0.7
    thrust_threshold=2.5,  # liner tear under a 3 mm point
    specific_thrust=1.0e7,  # paper and air: an order below wood
    flute_resistance=50.0,
    smear_resistance=0.0,
    smear_feed_rate=1.0e-3,
    rub_friction=0.5,  # steel on kraft paper
    walk_ratio=0.05,
    walk_correlation_time=0.05,
    runout_ratio=0.05,
    hole_lateral_stiffness=3.0e3,  # a 3 mm wall guides little and flexes
    hole_guide_length=0.003,
    hole_damping_ratio=0.3,
    hole_friction=0.5,
    crush_strength=1.0e6,  # edge crush of corrugated board, ~1 MPa
    torque_ratio=0.15,
)

MATERIALS: dict[str, DrillingMaterial] = {m.name: m for m in (WOOD, PLA, CARTON)}


def material(name: str) -> DrillingMaterial:
    """Look up a material preset by name ("wood", "pla", "carton")."""
    if name not in MATERIALS:
        raise ValueError(f"unknown material {name!r}; choose one of {sorted(MATERIALS)}")
    return MATERIALS[name]
