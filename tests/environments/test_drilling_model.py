"""The bit-workpiece model: rubbing, engagement, feed, depth bound, guidance, puncture."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from telecoop_envs.physics.drilling_model import H_AXIS, H_DEPTH, H_ENTRY, S_HOLE_COUNT, DrillBit, DrillingModel
from telecoop_envs.physics.materials import CARTON, PLA, WOOD, DrillingMaterial, WorkpieceGeometry, material
from telecoop_envs.physics.workpiece import WORKPIECE_BODY, WorkpiecePlacement, add_workpiece

BIT = DrillBit(radius=0.0016, length=0.035)


class Rig:
    """A clamped workpiece at the origin and a free 1 kg 'tool' body whose site is the bit
    tip (z axis down, into the face), resting on the face. Gravity is off: the tests push
    with known forces, ramped (quasi-static) from the previous push."""

    def __init__(self, mat: DrillingMaterial) -> None:
        spec = mujoco.MjSpec()
        spec.option.gravity = [0.0, 0.0, 0.0]
        add_workpiece(spec, mat, WorkpiecePlacement((0.0, 0.0), "clamp", ((0.0, 0.0),), 4), table_height=0.0)
        self.top = mat.geometry.size[2]
        tool = spec.worldbody.add_body(name="tool", pos=[0.0, 0.0, self.top], quat=[0.0, 1.0, 0.0, 0.0])
        tool.add_freejoint()
        tool.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01], mass=1.0, contype=0, conaffinity=0)
        tool.add_site(name="tip")
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.tool = self.model.body("tool").id
        self.workpiece = self.model.body(WORKPIECE_BODY).id
        self.tip = self.model.site("tip").id
        self.drilling = DrillingModel(
            self.model, self.data, material=mat, bit=BIT, tool_body=self.tool, workpiece_body=self.workpiece, tip_site=self.tip, max_holes=4
        )
        self._push = np.zeros(2)  # (down, sideways) N

    def push(self, force: float, seconds: float, spindle: bool = True, lateral: float = 0.0, ramp: float = 0.2) -> None:
        """Push the tool down with ``force`` N and along +x with ``lateral`` N for ``seconds``."""
        m, d = self.model, self.data
        self.drilling.spindle_on = spindle
        n = int(round(seconds / m.opt.timestep))
        self.drilling.begin_step(n, np.random.default_rng(0))
        target = np.array([force, lateral])
        for i in range(n):
            down, side = self._push + min(1.0, (i + 1) * m.opt.timestep / ramp) * (target - self._push)
            mujoco.mj_step1(m, d)
            d.xfrc_applied[:] = 0.0
            self.drilling.tick_call()()
            d.xfrc_applied[self.tool, 0] += side
            d.xfrc_applied[self.tool, 2] -= down
            mujoco.mj_step2(m, d)
        self._push = target
        mujoco.mj_forward(m, d)


def test_no_feed_below_threshold() -> None:
    rig = Rig(WOOD)
    rig.push(0.7 * WOOD.thrust_threshold, 0.5)
    rig.push(0.7 * WOOD.thrust_threshold, 0.5)
    assert rig.drilling.hole_count == 0
    stats = rig.drilling.step_statistics
    assert stats["mean_thrust"] == pytest.approx(0.7 * WOOD.thrust_threshold, rel=0.05)


def test_no_feed_with_the_spindle_off() -> None:
    rig = Rig(WOOD)
    rig.push(15.0, 1.0, spindle=False)
    assert rig.drilling.hole_count == 0


def test_feed_increases_with_thrust_and_matches_the_feed_law() -> None:
    rates = []
    for force in (6.0, 10.0, 15.0):
        rig = Rig(WOOD)
        rig.push(force, 0.5)
        start = rig.drilling.holes[0].depth
        rig.push(force, 0.5)
        rates.append((rig.drilling.holes[0].depth - start) / 0.5)
    assert rates[0] < rates[1] < rates[2]
    # v = n (F - F_th - k_flute d) / (K_t r): at 15 N and ~5 mm depth
    depth = 0.75 * rates[2]  # mid-interval depth, m
    expected = (
        BIT.revolutions_per_second * (15.0 - WOOD.thrust_threshold - WOOD.flute_resistance * depth) / (WOOD.specific_thrust * BIT.radius)
    )
    assert rates[2] == pytest.approx(expected, rel=0.15)


def test_depth_is_bounded_by_the_bit_length() -> None:
    soft = DrillingMaterial(**{**WOOD.__dict__, "specific_thrust": 1.0e6, "flute_resistance": 0.0, "name": "soft"})
    rig = Rig(soft)
    rig.push(15.0, 2.0)
    assert rig.drilling.holes[0].depth == pytest.approx(BIT.length)
    assert not rig.drilling.holes[0].through


def test_pla_smears_at_low_feed() -> None:
    """Just above the plain threshold PLA does not start (smearing); wood does."""
    force = PLA.thrust_threshold + 1.0
    rig = Rig(PLA)
    rig.push(force, 1.0)
    assert rig.drilling.hole_count == 0
    wood = DrillingMaterial(**{**PLA.__dict__, "smear_resistance": 0.0, "name": "no-smear"})
    rig = Rig(wood)
    rig.push(force, 1.0)
    assert rig.drilling.hole_count == 1 and rig.drilling.holes[0].depth > 0.0


def test_carton_deflects_then_punctures_and_resistance_falls() -> None:
    rig = Rig(CARTON)
    rig.push(0.9 * CARTON.thrust_threshold, 1.0, ramp=0.8)
    deflection = rig.top - rig.data.site_xpos[rig.tip][2]
    assert deflection == pytest.approx(0.9 * CARTON.thrust_threshold / CARTON.surface_stiffness, rel=0.25)  # the board dents
    assert rig.drilling.hole_count == 0
    rig.push(4.0, 1.0)
    hole = rig.drilling.holes[0]
    assert hole.through and hole.depth == pytest.approx(CARTON.geometry.wall_thickness, rel=1e-6)
    rig.push(4.0, 0.05)
    assert rig.drilling.step_statistics["mean_thrust"] == 0.0  # nothing left to push on


def test_hole_guides_the_bit_and_loads_the_workpiece() -> None:
    rig = Rig(WOOD)
    rig.push(15.0, 1.0)
    entry = rig.drilling.holes[0].entry.copy()
    rig.push(5.0, 0.5, lateral=3.0)
    tip = rig.data.site_xpos[rig.tip]
    offset = tip[0] - entry[0]
    # held by the hole (the light test tool tilts about the upper guide; the tip spring is k/2)
    assert 0.0 < offset < 1.5 * 3.0 / (0.5 * WOOD.hole_lateral_stiffness)
    assert rig.drilling.step_statistics["mean_lateral_force"] == pytest.approx(3.0, rel=0.2)


def test_reaction_torque_acts_on_the_workpiece_only_while_cutting() -> None:
    rig = Rig(WOOD)
    rig.push(15.0, 0.3)
    torque_on = rig.data.xfrc_applied[rig.workpiece, 3:].copy()
    assert torque_on[2] < 0.0  # along the bit axis (down): the spindle drags the part
    rig.push(15.0, 0.05, spindle=False)
    assert np.allclose(rig.data.xfrc_applied[rig.workpiece, 5], 0.0, atol=1e-9)


def test_parameters_are_validated() -> None:
    with pytest.raises(ValueError, match="thrust_threshold"):
        DrillingMaterial(**{**WOOD.__dict__, "thrust_threshold": -1.0})
    with pytest.raises(ValueError, match="specific_thrust"):
        DrillingMaterial(**{**WOOD.__dict__, "specific_thrust": 0.0})
    with pytest.raises(ValueError, match="wall_thickness"):
        WorkpieceGeometry(size=(0.1, 0.1, 0.01), density=100.0, friction=0.4, wall_thickness=0.01)
    with pytest.raises(ValueError, match="spindle_speed_rpm"):
        DrillBit(radius=0.0016, length=0.035, spindle_speed_rpm=35_000.0)
    with pytest.raises(ValueError, match="unknown material 'steel'"):
        material("steel")


def test_flute_resistance_stalls_the_feed_where_it_balances_the_thrust() -> None:
    """Under a constant thrust F the hole deepens until k_flute d = F - F_threshold (the feed
    law's resistance grows with depth), so the depth settles at (F - F_th) / k_flute."""
    flute = DrillingMaterial(**{**WOOD.__dict__, "flute_resistance": 1500.0, "name": "stiff-flute"})  # N/m
    rig = Rig(flute)
    force = 6.0
    rig.push(force, 5.0)  # time constant K_t r / (n k_flute) = 0.64 s: about 8 of them
    stall = (force - flute.thrust_threshold) / flute.flute_resistance
    assert rig.drilling.holes[0].depth == pytest.approx(stall, rel=0.02)
    rig.push(force, 1.0)
    assert rig.drilling.holes[0].depth == pytest.approx(stall, rel=0.01)  # stalled, not creeping


def test_reaction_torque_is_the_cutting_torque_ratio_times_thrust_and_diameter() -> None:
    """While cutting straight down, the torque about the bit axis on the workpiece is
    M = c F D (c = torque_ratio) plus the hole wall's friction, which is small here."""
    rig = Rig(WOOD)
    rig.push(12.0, 0.6)
    rig.push(12.0, 0.1)  # steady: the ramp is over
    thrust = rig.drilling.step_statistics["mean_thrust"]
    torque = -rig.data.xfrc_applied[rig.workpiece, 5]  # about -z (the bit axis points down)
    assert thrust == pytest.approx(12.0, rel=0.05)
    assert torque == pytest.approx(WOOD.torque_ratio * 12.0 * 2.0 * BIT.radius, rel=0.1)
    # the tool takes the opposite torque (equal and opposite wrenches; the lever arms of the
    # tiny lateral guide forces about each body's centre of mass differ)
    assert rig.data.xfrc_applied[rig.tool, 5] == pytest.approx(-rig.data.xfrc_applied[rig.workpiece, 5], rel=1e-3)


def test_the_target_hole_is_the_deepest_within_the_capture_radius() -> None:
    """A bounce at touch-down leaves a 0.04 mm dimple 1 mm from where the bit then drills
    its 9 mm hole: the hole nearest the mark is the dimple, the hole at the mark is the
    deep one. Holes beyond the radius never count, however deep; equally deep holes go to
    the nearer."""
    rig = Rig(WOOD)
    snapshot = rig.drilling.snapshot()
    holes = [  # entry x, y (m), depth (m)
        (0.0002, 0.0, 0.00004),  # the dimple, nearest the mark at the origin
        (0.0012, 0.0, 0.009),  # the hole drilled 1 mm away, after the bounce
        (0.0060, 0.0, 0.020),  # a deeper hole, outside a 4.5 mm capture radius
    ]
    for k, (x, y, depth) in enumerate(holes):
        snapshot.holes[k, H_ENTRY : H_ENTRY + 3] = (x, y, rig.top)
        snapshot.holes[k, H_AXIS : H_AXIS + 3] = (0.0, 0.0, -1.0)
        snapshot.holes[k, H_DEPTH] = depth
    snapshot.state[S_HOLE_COUNT] = len(holes)
    rig.drilling.restore(snapshot)
    assert rig.drilling.deepest_hole((0.0, 0.0), 0.0045) == 1
    assert rig.drilling.deepest_hole((0.0, 0.0), 0.0007) == 0  # the deep hole is beyond this radius
    assert rig.drilling.deepest_hole((0.0, 0.0), 0.0001) == -1
    assert rig.drilling.deepest_hole((0.006, 0.0), 0.0045) == 2
    snapshot.holes[0, H_DEPTH] = 0.009  # as deep as the hole beside it: the nearer one wins
    rig.drilling.restore(snapshot)
    assert rig.drilling.deepest_hole((0.0, 0.0), 0.0045) == 0
