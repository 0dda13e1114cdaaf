"""Bit-workpiece interaction of a rotary tool: the forces MuJoCo cannot produce.

MuJoCo removes no material, so the drill bit does not collide with the workpiece
(``assets/tools/dremel.xml`` gives the bit its own collision group); this model applies
the interaction explicitly, every 1 ms tick, as equal and opposite wrenches on the tool
body and the workpiece body (``data.xfrc_applied``). So the F/T sensor of the drilling arm
measures the thrust, and the workpiece (and the arm securing it) feels the reaction.

All geometry is computed in the workpiece frame (the top face, +z, is the drilled face):

- **Rubbing** (bit on the face, outside any hole): a unilateral spring-damper normal
  force, Coulomb friction, and with the spindle on a lateral force that rotates at the
  spindle frequency (runout) plus a wandering walking force (an Ornstein-Uhlenbeck
  direction drawn from the env's ``np_random``), both proportional to the thrust.
- **Engagement**: with the spindle on, thrust above the material's threshold starts a
  hole where the bit axis meets the face, along the bit axis.
- **Feed**: the bit tip presses on the hole bottom (same spring-damper); the bottom moves
  at ``v = n (F - F_resist) / (K_t r)`` (mechanistic feed law, see
  :mod:`telecoop_envs.materials`), ``F_resist = F_threshold + k_flute depth + F_smear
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

from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from telecoop_envs.materials import DrillingMaterial

# Highest spindle speed the 1 ms loop represents: 30,000 rpm is 500 Hz, the Nyquist rate.
MAX_SPINDLE_SPEED_RPM = 25_000.0
THERMAL_TIME_CONSTANT = 0.3  # s: how fast the cutting zone's feed history (smearing) forgets
FRICTION_SLIP_SPEED = 1.0e-3  # m/s: below it Coulomb friction is regularised linearly
MIN_ENTRY_COSINE = 0.2  # a bit within ~78 deg of the face normal can start a hole

# Layout of the packed arrays handed to the kernel.
_HOLE_COLUMNS = 8  # entry (3, m), axis (3, unit), depth (m), through (0/1); workpiece frame
_STATS = 6  # sum of thrust (N), peak thrust (N), sum of lateral force (N), ticks with thrust, ticks, peak lateral (N)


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
    state: np.ndarray  # engaged hole (-1 none), spindle phase (rad), walk direction (2), mean feed (m/s), hole count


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
        material: the workpiece's material (:mod:`telecoop_envs.materials`).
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
        geometry = material.geometry
        self._params = _pack_params(material, bit, workpiece_mass, model.opt.timestep)
        self._ids = np.array(
            [tool_body, workpiece_body, tip_site, model.body_rootid[tool_body], model.body_rootid[workpiece_body]],
            dtype=np.int64,
        )
        self._holes = np.zeros((self.max_holes, _HOLE_COLUMNS))
        self._state = np.zeros(6)
        self._stats = np.zeros(_STATS)
        self._noise = np.zeros((1, 2))
        self._tick = 0
        self.spindle_on = False
        self.top_height = 0.5 * geometry.size[2]
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """No holes, bit free, noise processes at rest."""
        self._holes[:] = 0.0
        self._state[:] = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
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
        return tuple(
            Hole(entry=row[0:3].copy(), axis=row[3:6].copy(), depth=float(row[6]), through=bool(row[7]))
            for row in self._holes[: self.hole_count]
        )

    @property
    def hole_count(self) -> int:
        return int(self._state[5])

    @property
    def engaged_hole(self) -> int:
        """Index of the hole the bit is in, -1 when it is not in any hole."""
        return int(self._state[0])

    # ------------------------------------------------------------------ per step / tick
    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw this step's noise (from the env's generator) and clear the step's statistics."""
        self._noise = np_random.standard_normal((n_ticks, 2))
        self._tick = 0
        self._stats[:] = 0.0

    def apply(self) -> None:
        """One tick: add the interaction wrenches to ``data.xfrc_applied`` and advance the holes.

        Call after MuJoCo's position and velocity stages (``mj_step1``), before ``mj_step2``.
        """
        d = self.data
        _drilling_tick(
            self._params,
            self._state,
            self._holes,
            self._noise[min(self._tick, len(self._noise) - 1)],
            self.spindle_on,
            d.xpos,
            d.xmat,
            d.xipos,
            d.cvel,
            d.subtree_com,
            d.site_xpos,
            d.site_xmat,
            self._ids,
            d.xfrc_applied,
            self._stats,
        )
        self._tick += 1

    @property
    def step_statistics(self) -> dict[str, float]:
        """Bit-workpiece force over the last step: mean thrust while the bit pushes on the
        face or the hole bottom and peak thrust (N), mean lateral force over those ticks and
        peak lateral force (N), and the fraction of ticks with thrust."""
        s = self._stats
        contact = max(s[3], 1.0)
        return {
            "mean_thrust": float(s[0] / contact),
            "peak_thrust": float(s[1]),
            "mean_lateral_force": float(s[2] / contact),
            "peak_lateral_force": float(s[5]),
            "contact_fraction": float(s[3] / max(s[4], 1.0)),
        }


def _pack_params(material: DrillingMaterial, bit: DrillBit, workpiece_mass: float, dt: float) -> np.ndarray:
    """The kernel's parameter vector (see the index comments in :func:`_drilling_tick`)."""
    m = material
    geometry = m.geometry
    surface_damping = 2.0 * m.contact_damping_ratio * np.sqrt(m.surface_stiffness * workpiece_mass)
    lateral_damping = 2.0 * m.hole_damping_ratio * np.sqrt(m.hole_lateral_stiffness * workpiece_mass)
    feed_compliance = bit.revolutions_per_second / (m.specific_thrust * bit.radius)  # (m/s) per N
    return np.array(
        [
            m.surface_stiffness,  # 0
            surface_damping,  # 1
            m.thrust_threshold,  # 2
            feed_compliance,  # 3
            m.flute_resistance,  # 4
            m.smear_resistance,  # 5
            m.smear_feed_rate,  # 6
            m.rub_friction,  # 7
            m.walk_ratio,  # 8
            m.walk_correlation_time,  # 9
            m.runout_ratio,  # 10
            m.hole_lateral_stiffness,  # 11
            m.hole_guide_length,  # 12
            lateral_damping,  # 13
            m.hole_friction,  # 14
            m.crush_strength,  # 15
            m.torque_ratio,  # 16
            bit.radius,  # 17
            bit.length,  # 18
            geometry.drillable_thickness,  # 19
            0.5 * geometry.size[2],  # 20 top face height in the workpiece frame
            0.5 * geometry.size[0],  # 21
            0.5 * geometry.size[1],  # 22
            2.0 * np.pi * bit.revolutions_per_second,  # 23 spindle angular speed, rad/s
            dt,  # 24
            THERMAL_TIME_CONSTANT,  # 25
            FRICTION_SLIP_SPEED,  # 26
        ]
    )


@numba.njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@numba.njit(cache=True)
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def _rotate(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R v`` for a 3x3 rotation (numba's ``@`` would need a BLAS)."""
    return np.array([_dot(R[0], v), _dot(R[1], v), _dot(R[2], v)])


@numba.njit(cache=True)
def _rotate_back(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R^T v``."""
    return np.array([
        R[0, 0] * v[0] + R[1, 0] * v[1] + R[2, 0] * v[2],
        R[0, 1] * v[0] + R[1, 1] * v[1] + R[2, 1] * v[2],
        R[0, 2] * v[0] + R[1, 2] * v[1] + R[2, 2] * v[2],
    ])


@numba.njit(cache=True)
def _point_velocity(cvel: np.ndarray, subtree_com: np.ndarray, body: int, root: int, point: np.ndarray) -> np.ndarray:
    """World velocity of a point fixed to ``body`` (cvel is given at the root's subtree CoM)."""
    return cvel[body, 3:6] + _cross(cvel[body, 0:3], point - subtree_com[root])


@numba.njit(cache=True)
def _relative_velocity(R: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray, ids: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Velocity of the tool point over the coincident workpiece point, workpiece frame."""
    v_tool = _point_velocity(cvel, subtree_com, ids[0], ids[3], point)
    v_workpiece = _point_velocity(cvel, subtree_com, ids[1], ids[4], point)
    return _rotate_back(R, v_tool - v_workpiece)


@numba.njit(cache=True)
def _apply_pair(xfrc: np.ndarray, xipos: np.ndarray, ids: np.ndarray, force: np.ndarray, point: np.ndarray) -> None:
    """Force (world) on the tool at ``point``, its opposite on the workpiece."""
    tool, workpiece = ids[0], ids[1]
    xfrc[tool, 0:3] += force
    xfrc[tool, 3:6] += _cross(point - xipos[tool], force)
    xfrc[workpiece, 0:3] -= force
    xfrc[workpiece, 3:6] -= _cross(point - xipos[workpiece], force)


@numba.njit(cache=True)
def _drilling_tick(P, S, H, noise, spindle_on, xpos, xmat, xipos, cvel, subtree_com, site_xpos, site_xmat, ids, xfrc, T):  # type: ignore[no-untyped-def]
    tool, workpiece, site = ids[0], ids[1], ids[2]
    k_s, c_s, f_threshold, feed_compliance = P[0], P[1], P[2], P[3]
    radius, bit_length, thickness, top = P[17], P[18], P[19], P[20]
    dt = P[24]

    R = xmat[workpiece].reshape(3, 3)
    origin = xpos[workpiece]
    tip_world = site_xpos[site]
    axis_world = site_xmat[site].reshape(3, 3)[:, 2].copy()
    tip = _rotate_back(R, tip_world - origin)
    axis = _rotate_back(R, axis_world)

    # Noise processes run with the spindle: phase of the runout, walking direction (OU).
    if spindle_on:
        S[1] = (S[1] + P[23] * dt) % (2.0 * np.pi)
        tau = P[9]
        S[2] += -S[2] * dt / tau + np.sqrt(2.0 * dt / tau) * noise[0]
        S[3] += -S[3] * dt / tau + np.sqrt(2.0 * dt / tau) * noise[1]

    # Which hole is the bit in? It stays in its hole until the tip rises above the entry.
    k = int(S[0])
    if k >= 0 and _dot(tip - H[k, 0:3], H[k, 3:6]) < 0.0:
        k = -1
    if k < 0:
        for j in range(int(S[5])):
            rel = tip - H[j, 0:3]
            z = _dot(rel, H[j, 3:6])
            radial = rel - z * H[j, 3:6]
            if 0.0 <= z < bit_length and np.sqrt(_dot(radial, radial)) < radius:
                k = j
                break
    S[0] = k
    T[4] += 1.0
    thrust = 0.0
    lateral = 0.0

    if k < 0:
        # ---------------------------------------------------------------- rubbing on the face
        penetration = top - tip[2]
        if penetration > 0.0 and abs(tip[0]) <= P[21] and abs(tip[1]) <= P[22]:
            v = _relative_velocity(R, cvel, subtree_com, ids, tip_world)
            normal = k_s * penetration - c_s * v[2]
            if normal > 0.0:
                f = np.zeros(3)
                f[2] = normal
                slip = np.sqrt(v[0] * v[0] + v[1] * v[1] + P[26] * P[26])
                f[0] = -P[7] * normal * v[0] / slip
                f[1] = -P[7] * normal * v[1] / slip
                if spindle_on:
                    f[0] += normal * (P[10] * P[7] * np.cos(S[1]) + P[8] * S[2])
                    f[1] += normal * (P[10] * P[7] * np.sin(S[1]) + P[8] * S[3])
                    # friction torque of the rotating lips on the face (flat disc: 2/3 mu F r)
                    torque = (2.0 / 3.0) * P[7] * normal * radius * _rotate(R, axis)
                    xfrc[tool, 3:6] -= torque
                    xfrc[workpiece, 3:6] += torque
                    smear = P[5] * np.exp(-S[4] / P[6])
                    n_holes = int(S[5])
                    if normal > f_threshold + smear and n_holes < H.shape[0] and axis[2] < -MIN_ENTRY_COSINE:
                        # the lips bite: a hole starts where the bit axis meets the face
                        H[n_holes, 0:3] = tip + axis * (penetration / axis[2])
                        H[n_holes, 2] = top
                        H[n_holes, 3:6] = axis / np.sqrt(_dot(axis, axis))
                        H[n_holes, 6] = 0.0
                        H[n_holes, 7] = 0.0
                        S[5] = n_holes + 1
                        S[0] = n_holes
                _apply_pair(xfrc, xipos, ids, _rotate(R, f), tip_world)
                thrust = normal
                lateral = np.sqrt(f[0] * f[0] + f[1] * f[1])
        S[4] += -S[4] * dt / P[25]
    else:
        # ---------------------------------------------------------------- in a hole
        entry = H[k, 0:3]
        u = H[k, 3:6]
        depth = H[k, 6]
        through = H[k, 7] > 0.5
        z = _dot(tip - entry, u)
        v_tip = _relative_velocity(R, cvel, subtree_com, ids, tip_world)
        z_rate = _dot(v_tip, u)
        wall = thickness / max(-u[2], MIN_ENTRY_COSINE)  # wall length along this axis
        if not through and z > depth:
            thrust = max(0.0, k_s * (z - depth) + c_s * z_rate)
        feed_rate = 0.0
        if spindle_on and thrust > 0.0:
            resist = f_threshold + P[4] * depth + P[5] * np.exp(-S[4] / P[6])
            feed_rate = max(0.0, thrust - resist) * feed_compliance
        S[4] += (feed_rate - S[4]) * dt / P[25]
        depth = min(depth + feed_rate * dt, bit_length)
        if depth >= wall:
            depth = wall
            H[k, 7] = 1.0
        H[k, 6] = depth

        # guidance over the bit's engaged section [s0, s1] along the hole
        material_end = wall if H[k, 7] > 0.5 else depth
        s1 = min(z, material_end)
        s0 = max(0.0, z - bit_length)
        engaged = s1 - s0
        if engaged > 0.0:
            guide = min(engaged, P[12]) / P[12]
            k_lat = 0.5 * P[11] * guide
            c_lat = 0.5 * P[13] * np.sqrt(guide)
            cap = 0.5 * P[15] * 2.0 * radius * engaged
            for s in (s0, s1):
                point = tip - axis * (z - s)
                rel = point - entry
                offset = rel - _dot(rel, u) * u
                point_world = origin + _rotate(R, point)
                v = _relative_velocity(R, cvel, subtree_com, ids, point_world)
                v_perp = v - _dot(v, u) * u
                f = -k_lat * offset - c_lat * v_perp
                magnitude = np.sqrt(_dot(f, f))
                if magnitude > cap:
                    f *= cap / magnitude
                    magnitude = cap
                lateral += magnitude
                _apply_pair(xfrc, xipos, ids, _rotate(R, f), point_world)
        axial = -thrust - P[14] * lateral * np.tanh(z_rate / P[26])
        _apply_pair(xfrc, xipos, ids, _rotate(R, axial * u), tip_world)
        if spindle_on:
            torque = (P[16] * thrust * 2.0 * radius + P[14] * lateral * radius) * _rotate(R, u)
            xfrc[tool, 3:6] -= torque
            xfrc[workpiece, 3:6] += torque

    if thrust > 0.0:
        T[3] += 1.0
    T[0] += thrust
    T[1] = max(T[1], thrust)
    T[2] += lateral
    T[5] = max(T[5], lateral)
