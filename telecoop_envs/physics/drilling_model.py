"""Bit-workpiece interaction of a rotary tool: the forces MuJoCo cannot produce.

MuJoCo removes no material, so the drill bit does not collide with the workpiece
(``assets/tools/dremel.xml`` gives the bit its own collision group); this model applies
the interaction explicitly, every 1 ms tick, as equal and opposite wrenches on the tool
body and the workpiece body (``data.xfrc_applied``). So the F/T sensor of the drilling arm
measures the thrust, and the workpiece (and the arm securing it) feels the reaction.

All geometry is computed in the workpiece frame (the top face, +z, is the drilled face):

- **Rubbing** (bit on the face, outside any hole): a unilateral spring-damper normal
  force (only for a tip that reached the face from above: one that entered the part's
  outline through a side, or that reaches a hole's line that way, is left to MuJoCo's
  contacts of the tool body), Coulomb friction, and with the spindle on a lateral force
  that rotates at the spindle frequency (runout) plus a wandering walking force (an Ornstein-Uhlenbeck
  direction drawn from the env's ``np_random``), both proportional to the thrust.
- **Engagement**: with the spindle on, thrust above the material's threshold starts a
  hole where the bit axis meets the face, along the bit axis.
- **Feed**: the bit tip presses on the hole bottom (same spring-damper); the bottom moves
  at ``v = n (F - F_resist) / (K_t r)`` (mechanistic feed law, see
  :mod:`telecoop_envs.physics.materials`), ``F_resist = F_threshold + k_flute depth + F_smear
  exp(-v_mean/v_smear)``; the bit's length bounds the depth; a hole deeper than the wall
  goes through and the bottom disappears (carton punctures).
- **Guidance**: once in a hole, the bit's engaged section is held on the hole axis by two
  lateral spring-dampers at its ends (lateral and tilt stiffness, capped at the wall's
  crushing strength), with axial friction proportional to the lateral load.
- **Reaction torque** about the bit axis while cutting, ``M = c F D`` (on the workpiece
  along the spindle rotation, the opposite on the tool); it stops with the spindle.

The hole table (entry point, axis, depth, through flag per hole) is the model's state:
:meth:`DrillingModel.snapshot` and :meth:`DrillingModel.restore` save and restore it.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from telecoop_envs.core.step_noise import StepNoise, next_noise_row
from telecoop_envs.physics.materials import DrillingMaterial
from telecoop_envs.physics.rigid_body import add_scaled_force_at_point, dot, point_velocity_into, rotate_back_into, rotate_into

# Highest spindle speed the 1 ms loop represents: 30,000 rpm is 500 Hz, the Nyquist rate.
MAX_SPINDLE_SPEED_RPM = 25_000.0
THERMAL_TIME_CONSTANT = 0.3  # s: how fast the cutting zone's feed history (smearing) forgets
FRICTION_SLIP_SPEED = 1.0e-3  # m/s: below it Coulomb friction is regularised linearly
MIN_ENTRY_COSINE = 0.2  # a bit within ~78 deg of the face normal can start a hole

# Packed arrays of the compiled tick, one named index per entry.
# Parameters (DrillingModel._params): material, bit, geometry and loop constants, SI.
(
    P_SURFACE_STIFFNESS,  # N/m, face and hole bottom
    P_SURFACE_DAMPING,  # N s/m
    P_THRUST_THRESHOLD,  # N: the lips bite above it
    P_FEED_COMPLIANCE,  # (m/s) of feed per N of excess thrust
    P_FLUTE_RESISTANCE,  # N per m of depth
    P_SMEAR_RESISTANCE,  # N at zero feed (PLA)
    P_SMEAR_FEED_RATE,  # m/s: feed at which smearing has fallen by 1/e
    P_RUB_FRICTION,  # Coulomb coefficient, bit on the face
    P_WALK_RATIO,  # walking force per N of thrust
    P_WALK_CORRELATION_TIME,  # s
    P_RUNOUT_RATIO,  # runout force per N of friction
    P_HOLE_LATERAL_STIFFNESS,  # N/m, whole engaged section
    P_HOLE_GUIDE_LENGTH,  # m: engaged length of full guidance
    P_HOLE_LATERAL_DAMPING,  # N s/m
    P_HOLE_FRICTION,  # axial friction per N of lateral load
    P_CRUSH_STRENGTH,  # Pa: caps the guidance force per projected area
    P_TORQUE_RATIO,  # reaction torque per (thrust x diameter)
    P_BIT_RADIUS,  # m
    P_BIT_LENGTH,  # m
    P_THICKNESS,  # m: drillable wall thickness along the normal
    P_TOP_HEIGHT,  # m: top face height in the workpiece frame
    P_HALF_X,  # m: face half-extents
    P_HALF_Y,
    P_SPINDLE_RATE,  # rad/s
    P_DT,  # s
    P_THERMAL_TIME,  # s
    P_SLIP_SPEED,  # m/s
    N_PARAMS,
) = range(28)
# State (DrillingModel._state): engaged hole (-1 none), spindle phase (rad), walking
# direction (2, an OU process), mean feed (m/s, filtered), number of holes, and whether
# the tip is over the face having come from above (1), or not (0: in a hole, outside the
# outline, or inside the part through its side).
S_ENGAGED_HOLE, S_SPINDLE_PHASE, S_WALK_X, S_WALK_Y, S_MEAN_FEED, S_HOLE_COUNT, S_FROM_ABOVE, S_SPINDLE_ON, N_STATE = range(9)
# Hole table columns (workpiece frame): entry (3, m), axis (3, unit), depth (m), through (0/1).
H_ENTRY, H_AXIS, H_DEPTH, H_THROUGH, N_HOLE_COLUMNS = 0, 3, 6, 7, 8
# Step statistics: thrust sum (N), peak thrust (N), lateral force sum (N), ticks with
# thrust, ticks, peak lateral force (N).
ST_THRUST_SUM, ST_THRUST_PEAK, ST_LATERAL_SUM, ST_CONTACT_TICKS, ST_TICKS, ST_LATERAL_PEAK, N_STATS = range(7)
# Body and site ids: tool, workpiece, tip site, and the tool's and workpiece's root bodies.
ID_TOOL, ID_WORKPIECE, ID_TIP_SITE, ID_TOOL_ROOT, ID_WORKPIECE_ROOT, N_IDS = range(6)


# Rows of the tick's scratch vectors (N_WORK_ROWS, 3): filled and read within one tick, so
# the tick allocates nothing.
(
    W_TIP, W_AXIS, W_AXIS_WORLD, W_OFFSET, W_VELOCITY, W_TOOL_VELOCITY, W_PIECE_VELOCITY, W_DIFFERENCE, W_FORCE,
    W_WORLD_FORCE, W_POINT, W_POINT_WORLD, N_WORK_ROWS,
) = range(13)  # fmt: skip


# Inside the tick: where the bit is (the workpiece frame R, origin (world); the tip and the
# bit axis in that frame; the tip in the world), the two bodies the wrenches act on, and
# the scratch vectors (rows ``W_*``).
BitPose = namedtuple("BitPose", ["R", "origin", "tip", "axis", "tip_world"])
BodyPair = namedtuple("BodyPair", ["cvel", "subtree_com", "xipos", "ids", "xfrc", "work"])


class BodyKinematics(NamedTuple):
    """Views of the MjData arrays the drilling tick reads (world frame, SI)."""

    xpos: np.ndarray
    xmat: np.ndarray
    xipos: np.ndarray
    cvel: np.ndarray
    subtree_com: np.ndarray
    site_xpos: np.ndarray
    site_xmat: np.ndarray


@dataclass(frozen=True)
class DrillBit:
    """The rotary tool's bit.

    Attributes:
        radius: bit radius, m (a 3.2 mm Dremel bit: 1.6 mm).
        length: exposed flute length from the collet, m; bounds the hole depth.
        spindle_speed_rpm: spindle speed, revolutions per minute (Dremel 4000:
            5,000-35,000; at most 25,000 here, so the 1 kHz loop resolves the rotation).
    """

    radius: float
    length: float
    spindle_speed_rpm: float = 10_000.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius) and 0.0 < self.radius < 0.02):
            raise ValueError(f"DrillBit.radius must be in (0, 0.02) m, got {self.radius}")
        if not (np.isfinite(self.length) and 0.0 < self.length < 0.2):
            raise ValueError(f"DrillBit.length must be in (0, 0.2) m, got {self.length}")
        if not (np.isfinite(self.spindle_speed_rpm) and 0.0 < self.spindle_speed_rpm <= MAX_SPINDLE_SPEED_RPM):
            raise ValueError(
                f"DrillBit.spindle_speed_rpm must be in (0, {MAX_SPINDLE_SPEED_RPM:g}] rpm (the 1 kHz loop "
                f"cannot resolve faster rotation), got {self.spindle_speed_rpm}"
            )

    @property
    def revolutions_per_second(self) -> float:
        return self.spindle_speed_rpm / 60.0


@dataclass(frozen=True)
class DrillingState:
    """A copy of the drilling model's state (hole table, engagement, noise processes)."""

    holes: np.ndarray  # (max_holes, 8) workpiece frame: entry (m), axis, depth (m), through
    # engaged hole (-1 none), spindle phase (rad), walk direction (2), mean feed (m/s),
    # hole count, whether the tip came from above, spindle on
    state: np.ndarray


@dataclass(frozen=True)
class Hole:
    """One hole, in the workpiece frame: entry point on the face (m), unit axis into the
    material, depth along the axis (m), and whether it goes through the wall."""

    entry: np.ndarray
    axis: np.ndarray
    depth: float
    through: bool


class DrillingModel:
    """The drilling interaction between one tool body and one workpiece body.

    Args:
        model, data: the compiled scene and its data.
        material: the workpiece's material (:mod:`telecoop_envs.physics.materials`).
        bit: the drill bit.
        tool_body: body id of the tool (the bit is rigid with it).
        workpiece_body: body id of the workpiece (top face at ``+size_z/2``).
        tip_site: site at the bit tip, its z axis along the bit toward the tip.
        max_holes: capacity of the hole table; with it full, the bit only rubs.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        material: DrillingMaterial,
        bit: DrillBit,
        tool_body: int,
        workpiece_body: int,
        tip_site: int,
        max_holes: int = 8,
    ) -> None:
        if max_holes < 1:
            raise ValueError(f"max_holes must be >= 1, got {max_holes}")
        self.model, self.data = model, data
        self.material, self.bit = material, bit
        self.max_holes = int(max_holes)
        workpiece_mass = float(model.body_subtreemass[workpiece_body])
        self._params = _pack_params(material, bit, workpiece_mass, model.opt.timestep)
        ids = np.zeros(N_IDS, dtype=np.int64)
        ids[ID_TOOL], ids[ID_WORKPIECE], ids[ID_TIP_SITE] = tool_body, workpiece_body, tip_site
        ids[ID_TOOL_ROOT], ids[ID_WORKPIECE_ROOT] = model.body_rootid[tool_body], model.body_rootid[workpiece_body]
        self._ids = ids
        self._kinematics = BodyKinematics(
            xpos=data.xpos,
            xmat=data.xmat,
            xipos=data.xipos,
            cvel=data.cvel,
            subtree_com=data.subtree_com,
            site_xpos=data.site_xpos,
            site_xmat=data.site_xmat,
        )
        self._holes = np.zeros((self.max_holes, N_HOLE_COLUMNS))
        self._holes_read_only = self._holes.view()
        self._holes_read_only.flags.writeable = False
        self._state = np.zeros(N_STATE)
        self._stats = np.zeros(N_STATS)
        self._work = np.zeros((N_WORK_ROWS, 3))  # the tick's scratch vectors
        self._noise = StepNoise(2)
        self.top_height = 0.5 * material.geometry.size[2]
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """No holes, bit free, noise processes at rest."""
        self._holes[:] = 0.0
        self._state[:] = 0.0
        self._state[S_ENGAGED_HOLE] = -1.0
        self._stats[:] = 0.0

    def snapshot(self) -> DrillingState:
        return DrillingState(holes=self._holes.copy(), state=self._state.copy())

    def restore(self, snapshot: DrillingState) -> None:
        if snapshot.holes.shape != self._holes.shape or snapshot.state.shape != self._state.shape:
            raise ValueError(
                f"drilling snapshot has holes {snapshot.holes.shape} and state {snapshot.state.shape}, "
                f"this model needs {self._holes.shape} and {self._state.shape}"
            )
        self._holes[:] = snapshot.holes
        self._state[:] = snapshot.state

    @property
    def holes(self) -> tuple[Hole, ...]:
        """Holes drilled so far, in the order they were started."""
        return tuple(self.hole(k) for k in range(self.hole_count))

    def hole(self, k: int) -> Hole:
        """A copy of hole ``k`` (in the order the holes were started)."""
        if not 0 <= k < self.hole_count:
            raise IndexError(f"hole {k} does not exist; {self.hole_count} drilled")
        row = self._holes[k]
        return Hole(
            entry=row[H_ENTRY : H_ENTRY + 3].copy(),
            axis=row[H_AXIS : H_AXIS + 3].copy(),
            depth=float(row[H_DEPTH]),
            through=bool(row[H_THROUGH]),
        )

    @property
    def hole_rows(self) -> np.ndarray:
        """The drilled holes' rows of the packed hole table, columns ``H_*`` (workpiece frame:
        entry (m), unit axis, depth (m), through), read-only."""
        return self._holes_read_only[: self.hole_count]

    def deepest_hole(self, point: tuple[float, float] | np.ndarray, radius: float) -> int:
        """Index of the deepest hole whose entry lies within ``radius`` (m) of ``point`` in
        the face's plane (its x and y, workpiece frame, m); -1 when none does. Of equally
        deep holes, the nearer one (then the later one). A dimple left where the bit
        skated or bounced off is not the hole that was drilled next to it."""
        best, best_depth, best_distance = -1, -1.0, radius
        x, y = float(point[0]), float(point[1])
        for k in range(self.hole_count):
            dx, dy = self._holes[k, H_ENTRY] - x, self._holes[k, H_ENTRY + 1] - y
            distance = math.sqrt(dx * dx + dy * dy)
            if distance > radius:
                continue
            depth = self._holes[k, H_DEPTH]
            if depth > best_depth or (depth == best_depth and distance <= best_distance):
                best, best_depth, best_distance = k, depth, distance
        return best

    @property
    def hole_count(self) -> int:
        return int(self._state[S_HOLE_COUNT])

    @property
    def engaged_hole(self) -> int:
        """Index of the hole the bit is in, -1 when it is not in any hole."""
        return int(self._state[S_ENGAGED_HOLE])

    # ------------------------------------------------------------------ per step / tick
    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw this step's noise (from the env's generator) and clear the step's statistics."""
        self._noise.draw(n_ticks, np_random)
        self._stats[:] = 0.0

    def tick_call(self) -> KernelCall:
        """One tick adds the interaction wrenches to ``data.xfrc_applied`` and advances the
        holes; it runs after MuJoCo's position and velocity stages (``mj_step1``), before
        ``mj_step2``."""
        noise = self._noise
        arguments = (self._params, self._state, self._holes, noise.table, noise.tick, *self._kinematics, self._ids,
                     self.data.xfrc_applied, self._stats, self._work)  # fmt: skip
        return KernelCall(drilling_tick, arguments)

    @property
    def spindle_on(self) -> bool:
        """Whether the spindle runs (set between steps)."""
        return bool(self._state[S_SPINDLE_ON])

    @spindle_on.setter
    def spindle_on(self, on: bool) -> None:
        self._state[S_SPINDLE_ON] = float(bool(on))

    def peak_thrust_and_contact(self) -> tuple[float, bool]:
        """The last step's peak thrust (N) and whether the bit pushed on the face or a hole
        bottom at any of its ticks (what the reward reads of :attr:`step_statistics`)."""
        return float(self._stats[ST_THRUST_PEAK]), bool(self._stats[ST_CONTACT_TICKS] > 0.0)

    @property
    def step_statistics(self) -> dict[str, float]:
        """Bit-workpiece force over the last step: mean thrust while the bit pushes on the
        face or the hole bottom and peak thrust (N), mean lateral force over those ticks and
        peak lateral force (N), and the fraction of ticks with thrust."""
        s = self._stats
        contact = max(s[ST_CONTACT_TICKS], 1.0)
        return {
            "mean_thrust": float(s[ST_THRUST_SUM] / contact),
            "peak_thrust": float(s[ST_THRUST_PEAK]),
            "mean_lateral_force": float(s[ST_LATERAL_SUM] / contact),
            "peak_lateral_force": float(s[ST_LATERAL_PEAK]),
            "contact_fraction": float(s[ST_CONTACT_TICKS] / max(s[ST_TICKS], 1.0)),
        }


def _pack_params(material: DrillingMaterial, bit: DrillBit, workpiece_mass: float, dt: float) -> np.ndarray:
    """The kernel's parameter vector, indexed by the ``P_*`` constants."""
    m = material
    geometry = m.geometry
    params = np.zeros(N_PARAMS)
    params[P_SURFACE_STIFFNESS] = m.surface_stiffness
    params[P_SURFACE_DAMPING] = 2.0 * m.contact_damping_ratio * np.sqrt(m.surface_stiffness * workpiece_mass)
    params[P_THRUST_THRESHOLD] = m.thrust_threshold
    params[P_FEED_COMPLIANCE] = bit.revolutions_per_second / (m.specific_thrust * bit.radius)
    params[P_FLUTE_RESISTANCE] = m.flute_resistance
    params[P_SMEAR_RESISTANCE] = m.smear_resistance
    params[P_SMEAR_FEED_RATE] = m.smear_feed_rate
    params[P_RUB_FRICTION] = m.rub_friction
    params[P_WALK_RATIO] = m.walk_ratio
    params[P_WALK_CORRELATION_TIME] = m.walk_correlation_time
    params[P_RUNOUT_RATIO] = m.runout_ratio
    params[P_HOLE_LATERAL_STIFFNESS] = m.hole_lateral_stiffness
    params[P_HOLE_GUIDE_LENGTH] = m.hole_guide_length
    params[P_HOLE_LATERAL_DAMPING] = 2.0 * m.hole_damping_ratio * np.sqrt(m.hole_lateral_stiffness * workpiece_mass)
    params[P_HOLE_FRICTION] = m.hole_friction
    params[P_CRUSH_STRENGTH] = m.crush_strength
    params[P_TORQUE_RATIO] = m.torque_ratio
    params[P_BIT_RADIUS] = bit.radius
    params[P_BIT_LENGTH] = bit.length
    params[P_THICKNESS] = geometry.drillable_thickness
    params[P_TOP_HEIGHT] = 0.5 * geometry.size[2]
    params[P_HALF_X] = 0.5 * geometry.size[0]
    params[P_HALF_Y] = 0.5 * geometry.size[1]
    params[P_SPINDLE_RATE] = 2.0 * np.pi * bit.revolutions_per_second
    params[P_DT] = dt
    params[P_THERMAL_TIME] = THERMAL_TIME_CONSTANT
    params[P_SLIP_SPEED] = FRICTION_SLIP_SPEED
    return params


@kernel
def _relative_velocity(pose: BitPose, bodies: BodyPair, point: np.ndarray) -> np.ndarray:
    """Velocity of the tool point over the coincident workpiece point, workpiece frame
    (m/s): the scratch row ``W_VELOCITY``, valid until the next call."""
    ids, work = bodies.ids, bodies.work
    v_tool, v_workpiece, difference = work[W_TOOL_VELOCITY], work[W_PIECE_VELOCITY], work[W_DIFFERENCE]
    point_velocity_into(bodies.cvel, bodies.subtree_com, ids[ID_TOOL], ids[ID_TOOL_ROOT], point, v_tool)
    point_velocity_into(bodies.cvel, bodies.subtree_com, ids[ID_WORKPIECE], ids[ID_WORKPIECE_ROOT], point, v_workpiece)
    for i in range(3):
        difference[i] = v_tool[i] - v_workpiece[i]
    rotate_back_into(pose.R, difference, work[W_VELOCITY])
    return work[W_VELOCITY]


@kernel
def _apply_pair(bodies: BodyPair, force: np.ndarray, point: np.ndarray) -> None:
    """Force (world) on the tool at ``point``, its opposite on the workpiece."""
    xfrc, xipos = bodies.xfrc, bodies.xipos
    tool, workpiece = bodies.ids[ID_TOOL], bodies.ids[ID_WORKPIECE]
    add_scaled_force_at_point(xfrc, xipos, tool, force, point, 1.0)
    add_scaled_force_at_point(xfrc, xipos, workpiece, force, point, -1.0)


@kernel
def _apply_local_pair(pose: BitPose, bodies: BodyPair, force: np.ndarray, point: np.ndarray) -> None:
    """:func:`_apply_pair` of a force given in the workpiece frame (N)."""
    world = bodies.work[W_WORLD_FORCE]
    rotate_into(pose.R, force, world)
    _apply_pair(bodies, world, point)


@kernel
def _apply_local_spindle_torque(pose: BitPose, bodies: BodyPair, magnitude: float, direction: np.ndarray) -> None:
    """:func:`_apply_spindle_torque` of ``magnitude`` (N m) about ``direction``, a unit
    vector in the workpiece frame."""
    world = bodies.work[W_WORLD_FORCE]
    rotate_into(pose.R, direction, world)
    for i in range(3):
        world[i] *= magnitude
    _apply_spindle_torque(bodies, world)


@kernel
def _apply_spindle_torque(bodies: BodyPair, torque: np.ndarray) -> None:
    """The spindle's torque (world) on the workpiece, its reaction on the tool."""
    bodies.xfrc[bodies.ids[ID_TOOL], 3:6] -= torque
    bodies.xfrc[bodies.ids[ID_WORKPIECE], 3:6] += torque


@kernel
def _advance_noise(params: np.ndarray, state: np.ndarray, noise: np.ndarray) -> None:
    """With the spindle on: the runout's phase turns, the walking direction wanders (OU)."""
    dt = params[P_DT]
    state[S_SPINDLE_PHASE] = (state[S_SPINDLE_PHASE] + params[P_SPINDLE_RATE] * dt) % (2.0 * np.pi)
    tau = params[P_WALK_CORRELATION_TIME]
    state[S_WALK_X] += -state[S_WALK_X] * dt / tau + np.sqrt(2.0 * dt / tau) * noise[0]
    state[S_WALK_Y] += -state[S_WALK_Y] * dt / tau + np.sqrt(2.0 * dt / tau) * noise[1]


@kernel
def _engaged_hole(params: np.ndarray, state: np.ndarray, holes: np.ndarray, tip: np.ndarray) -> int:
    """The hole the bit tip is in (-1 none). The bit stays in its hole until the tip rises
    above the entry; otherwise it enters a hole whose mouth it is within, if it came onto
    the face from above (a tip that reached a hole's line through the part's side, which
    the bit does not collide with, is not in the hole: a bottom spring on that depth would
    fling the part)."""
    k = int(state[S_ENGAGED_HOLE])
    if k >= 0 and _depth_along_hole(holes, k, tip) < 0.0:
        k = -1
    if k < 0 and state[S_FROM_ABOVE] > 0.0:
        for j in range(int(state[S_HOLE_COUNT])):
            z = _depth_along_hole(holes, j, tip)
            rx = (tip[0] - holes[j, H_ENTRY]) - z * holes[j, H_AXIS]
            ry = (tip[1] - holes[j, H_ENTRY + 1]) - z * holes[j, H_AXIS + 1]
            rz = (tip[2] - holes[j, H_ENTRY + 2]) - z * holes[j, H_AXIS + 2]
            if 0.0 <= z < params[P_BIT_LENGTH] and np.sqrt(rx * rx + ry * ry + rz * rz) < params[P_BIT_RADIUS]:
                k = j
                break
    return k


@kernel
def _depth_along_hole(holes: np.ndarray, k: int, point: np.ndarray) -> float:
    """How far ``point`` (workpiece frame, m) is past hole ``k``'s entry along its axis."""
    return (
        (point[0] - holes[k, H_ENTRY]) * holes[k, H_AXIS]
        + (point[1] - holes[k, H_ENTRY + 1]) * holes[k, H_AXIS + 1]
        + (point[2] - holes[k, H_ENTRY + 2]) * holes[k, H_AXIS + 2]
    )


@kernel
def _rub_on_face(
    params: np.ndarray, state: np.ndarray, holes: np.ndarray, spindle_on: bool, pose: BitPose, bodies: BodyPair
) -> tuple[float, float]:
    """The bit on the face outside any hole: normal spring-damper, Coulomb friction,
    runout and walking forces, the lips' friction torque, and the start of a hole when the
    thrust passes the threshold. Returns (thrust, lateral force), N."""
    tip, axis = pose.tip, pose.axis
    thrust, lateral = 0.0, 0.0
    penetration = params[P_TOP_HEIGHT] - tip[2]
    over_face = abs(tip[0]) <= params[P_HALF_X] and abs(tip[1]) <= params[P_HALF_Y]
    if not over_face or penetration <= 0.0:
        # the face can push the tip only if the tip reached it from above; a tip that
        # entered the part's outline below the face came through a side (the bit does not
        # collide in MuJoCo), and a spring on that depth would fling the part
        state[S_FROM_ABOVE] = 1.0 if over_face else 0.0
    if penetration > 0.0 and over_face and state[S_FROM_ABOVE] > 0.0:
        v = _relative_velocity(pose, bodies, pose.tip_world)
        normal = params[P_SURFACE_STIFFNESS] * penetration - params[P_SURFACE_DAMPING] * v[2]
        if normal > 0.0:
            mu = params[P_RUB_FRICTION]
            f = bodies.work[W_FORCE]
            f[2] = normal
            slip = np.sqrt(v[0] * v[0] + v[1] * v[1] + params[P_SLIP_SPEED] * params[P_SLIP_SPEED])
            f[0] = -mu * normal * v[0] / slip
            f[1] = -mu * normal * v[1] / slip
            if spindle_on:
                runout = params[P_RUNOUT_RATIO] * mu
                f[0] += normal * (runout * np.cos(state[S_SPINDLE_PHASE]) + params[P_WALK_RATIO] * state[S_WALK_X])
                f[1] += normal * (runout * np.sin(state[S_SPINDLE_PHASE]) + params[P_WALK_RATIO] * state[S_WALK_Y])
                # friction torque of the rotating lips on the face (flat disc: 2/3 mu F r)
                _apply_local_spindle_torque(pose, bodies, (2.0 / 3.0) * mu * normal * params[P_BIT_RADIUS], axis)
                _maybe_start_hole(params, state, holes, tip, axis, normal, penetration)
            _apply_local_pair(pose, bodies, f, pose.tip_world)
            thrust = normal
            lateral = np.sqrt(f[0] * f[0] + f[1] * f[1])
    state[S_MEAN_FEED] += -state[S_MEAN_FEED] * params[P_DT] / params[P_THERMAL_TIME]
    return thrust, lateral


@kernel
def _maybe_start_hole(
    params: np.ndarray, state: np.ndarray, holes: np.ndarray, tip: np.ndarray, axis: np.ndarray, normal: float, penetration: float
) -> None:
    """The lips bite once the normal force beats the threshold (and smearing): a hole
    starts where the bit axis meets the face, along the bit axis."""
    smear = params[P_SMEAR_RESISTANCE] * np.exp(-state[S_MEAN_FEED] / params[P_SMEAR_FEED_RATE])
    n_holes = int(state[S_HOLE_COUNT])
    if normal > params[P_THRUST_THRESHOLD] + smear and n_holes < holes.shape[0] and axis[2] < -MIN_ENTRY_COSINE:
        holes[n_holes, H_ENTRY : H_ENTRY + 3] = tip + axis * (penetration / axis[2])
        holes[n_holes, H_ENTRY + 2] = params[P_TOP_HEIGHT]
        holes[n_holes, H_AXIS : H_AXIS + 3] = axis / np.sqrt(dot(axis, axis))
        holes[n_holes, H_DEPTH] = 0.0
        holes[n_holes, H_THROUGH] = 0.0
        state[S_HOLE_COUNT] = n_holes + 1
        state[S_ENGAGED_HOLE] = n_holes


@kernel
def _cut_in_hole(
    params: np.ndarray, state: np.ndarray, holes: np.ndarray, k: int, spindle_on: bool, pose: BitPose, bodies: BodyPair
) -> tuple[float, float]:
    """The bit in hole ``k``: thrust on the bottom, feed, guidance, axial friction and
    the reaction torque. Returns (thrust, lateral force), N."""
    entry = holes[k, H_ENTRY : H_ENTRY + 3]
    u = holes[k, H_AXIS : H_AXIS + 3]
    depth = holes[k, H_DEPTH]
    through = holes[k, H_THROUGH] > 0.5
    z = _depth_along_hole(holes, k, pose.tip)
    z_rate = dot(_relative_velocity(pose, bodies, pose.tip_world), u)
    wall = params[P_THICKNESS] / max(-u[2], MIN_ENTRY_COSINE)  # wall length along this axis
    thrust = 0.0
    if not through and z > depth:
        thrust = max(0.0, params[P_SURFACE_STIFFNESS] * (z - depth) + params[P_SURFACE_DAMPING] * z_rate)
    _feed(params, state, holes, k, spindle_on, thrust, wall)
    material_end = wall if holes[k, H_THROUGH] > 0.5 else holes[k, H_DEPTH]
    lateral = _guide_bit(params, entry, u, z, material_end, pose, bodies)
    axial = -thrust - params[P_HOLE_FRICTION] * lateral * np.tanh(z_rate / params[P_SLIP_SPEED])
    f = bodies.work[W_FORCE]
    for i in range(3):
        f[i] = axial * u[i]
    _apply_local_pair(pose, bodies, f, pose.tip_world)
    if spindle_on:
        radius = params[P_BIT_RADIUS]
        torque = params[P_TORQUE_RATIO] * thrust * 2.0 * radius + params[P_HOLE_FRICTION] * lateral * radius
        _apply_local_spindle_torque(pose, bodies, torque, u)
    return thrust, lateral


@kernel
def _feed(params: np.ndarray, state: np.ndarray, holes: np.ndarray, k: int, spindle_on: bool, thrust: float, wall: float) -> None:
    """The hole bottom advances at ``v = (F - F_resist) * feed compliance``, with
    ``F_resist = threshold + k_flute depth + smearing``; the bit's length bounds the depth
    and a hole as deep as the wall goes through."""
    depth = holes[k, H_DEPTH]
    feed_rate = 0.0
    if spindle_on and thrust > 0.0:
        smear = params[P_SMEAR_RESISTANCE] * np.exp(-state[S_MEAN_FEED] / params[P_SMEAR_FEED_RATE])
        resist = params[P_THRUST_THRESHOLD] + params[P_FLUTE_RESISTANCE] * depth + smear
        feed_rate = max(0.0, thrust - resist) * params[P_FEED_COMPLIANCE]
    state[S_MEAN_FEED] += (feed_rate - state[S_MEAN_FEED]) * params[P_DT] / params[P_THERMAL_TIME]
    depth = min(depth + feed_rate * params[P_DT], params[P_BIT_LENGTH])
    if depth >= wall:
        depth = wall
        holes[k, H_THROUGH] = 1.0
    holes[k, H_DEPTH] = depth


@kernel
def _guide_bit(
    params: np.ndarray, entry: np.ndarray, u: np.ndarray, z: float, material_end: float, pose: BitPose, bodies: BodyPair
) -> float:
    """Two lateral spring-dampers at the ends of the bit's engaged section ``[s0, s1]``
    along the hole hold it on the axis (lateral and tilt stiffness), each capped at the
    wall's crushing strength. Returns the lateral force, N."""
    bit_length, guide_length = params[P_BIT_LENGTH], params[P_HOLE_GUIDE_LENGTH]
    s1 = min(z, material_end)
    s0 = max(0.0, z - bit_length)
    engaged = s1 - s0
    lateral = 0.0
    if engaged > 0.0:
        guide = min(engaged, guide_length) / guide_length
        k_lat = 0.5 * params[P_HOLE_LATERAL_STIFFNESS] * guide
        c_lat = 0.5 * params[P_HOLE_LATERAL_DAMPING] * np.sqrt(guide)
        cap = 0.5 * params[P_CRUSH_STRENGTH] * 2.0 * params[P_BIT_RADIUS] * engaged
        work = bodies.work
        point, point_world, f = work[W_POINT], work[W_POINT_WORLD], work[W_FORCE]
        for s in (s0, s1):
            for i in range(3):
                point[i] = pose.tip[i] - pose.axis[i] * (z - s)
            along = (point[0] - entry[0]) * u[0] + (point[1] - entry[1]) * u[1] + (point[2] - entry[2]) * u[2]
            rotate_into(pose.R, point, point_world)
            for i in range(3):
                point_world[i] += pose.origin[i]
            v = _relative_velocity(pose, bodies, point_world)
            v_along = dot(v, u)
            for i in range(3):
                offset = (point[i] - entry[i]) - along * u[i]
                f[i] = -k_lat * offset - c_lat * (v[i] - v_along * u[i])
            magnitude = np.sqrt(dot(f, f))
            if magnitude > cap:
                for i in range(3):
                    f[i] *= cap / magnitude
                magnitude = cap
            lateral += magnitude
            _apply_local_pair(pose, bodies, f, point_world)
    return lateral


@kernel
def drilling_tick(
    params: np.ndarray,
    state: np.ndarray,
    holes: np.ndarray,
    noise_table: np.ndarray,
    noise_tick: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xipos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    site_xpos: np.ndarray,
    site_xmat: np.ndarray,
    ids: np.ndarray,
    xfrc: np.ndarray,
    stats: np.ndarray,
    work: np.ndarray,
) -> None:
    """One tick of the bit-workpiece interaction (see the module docstring).

    Args:
        params, state, holes, stats: the packed arrays (``P_*``, ``S_*``, ``H_*``, ``ST_*``);
            state, holes and stats are updated.
        noise_table, noise_tick: the step's :class:`StepNoise` (two standard-normal draws
            per tick, for the walking direction).
        xpos ... site_xmat: :class:`BodyKinematics`.
        ids: body and site ids (``ID_*``).
        xfrc: ``data.xfrc_applied``; the wrenches are added to it.
        work: (N_WORK_ROWS, 3) scratch vectors (rows ``W_*``).
    """
    workpiece, site = ids[ID_WORKPIECE], ids[ID_TIP_SITE]
    R = xmat[workpiece].reshape(3, 3)
    origin = xpos[workpiece]
    tip_world = site_xpos[site]
    offset, axis_world = work[W_OFFSET], work[W_AXIS_WORLD]
    for i in range(3):
        offset[i] = tip_world[i] - origin[i]
        axis_world[i] = site_xmat[site, 3 * i + 2]  # the tip frame's z axis, world
    tip, axis = work[W_TIP], work[W_AXIS]
    rotate_back_into(R, offset, tip)
    rotate_back_into(R, axis_world, axis)
    pose = BitPose(R, origin, tip, axis, tip_world)
    bodies = BodyPair(cvel, subtree_com, xipos, ids, xfrc, work)
    noise = next_noise_row(noise_table, noise_tick)
    spindle_on = state[S_SPINDLE_ON] > 0.0
    if spindle_on:
        _advance_noise(params, state, noise)
    k = _engaged_hole(params, state, holes, tip)
    state[S_ENGAGED_HOLE] = k
    stats[ST_TICKS] += 1.0
    if k < 0:
        thrust, lateral = _rub_on_face(params, state, holes, spindle_on, pose, bodies)
    else:
        # in a hole the tip is below the face but not on it: should it leave the hole
        # sideways, the face must not spring it back from that depth
        state[S_FROM_ABOVE] = 0.0
        thrust, lateral = _cut_in_hole(params, state, holes, k, spindle_on, pose, bodies)
    if thrust > 0.0:
        stats[ST_CONTACT_TICKS] += 1.0
    stats[ST_THRUST_SUM] += thrust
    stats[ST_THRUST_PEAK] = max(stats[ST_THRUST_PEAK], thrust)
    stats[ST_LATERAL_SUM] += lateral
    stats[ST_LATERAL_PEAK] = max(stats[ST_LATERAL_PEAK], lateral)
