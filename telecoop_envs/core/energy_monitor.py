"""Energy monitor (passivity observer) on the loop's ports.

Every port has a power ``P`` (W), the power that element delivers to what it drives, and
the monitor integrates it every tick into energy *in* (``P > 0``: the element injected
energy) and *out* (``P < 0``: it absorbed energy), in J since reset. Ports:

- ``controller_<arm>``: the arm's task-space controller wrench on the tool's twist (the
  impedance law's power; the FIC stores and returns energy, its damping dissipates);
- ``environment_<arm>``: the environment's wrench on the tool (F/T sensor, tool weight
  removed) on the tool's twist;
- in haptic mode, ``hand`` (the operator's hand on the handle), ``master_she`` (FIC_SHE
  on the handle) and ``channel_master`` (the fed-back wrench ``K_A F_FB`` rendered on the
  handle: the channel's master port). The channel's replica port is the teleoperated
  arm's ``controller_<arm>``: the master's delayed pose (or virtual force) acts on the
  replica through that controller.

A loop that stays passive shows the controllers and the channel returning no more energy
than was put in (``out`` >= ``in`` over time, up to what is stored in springs and moving
masses); ``info["energy"]`` reports every port.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from controllers.compiled import kernel

# Columns of ArmPortInputs.sites (n_arms, 2).
SITE_TCP, SITE_FT = 0, 1


class ArmPortInputs(NamedTuple):
    """The arrays the arm ports' powers are computed from (views, refreshed in place).

    Attributes:
        jacobian: (n_arms, 6, nv) world-aligned TCP Jacobians.
        qvel: (nv,) joint velocities, rad/s.
        dof_index: (n_arms, 7) each arm's joints in ``qvel`` and the Jacobian.
        site_xpos: (nsite, 3) site positions, world frame, m.
        sites: (n_arms, 2) rows of each arm's TCP site and F/T site in ``site_xpos``.
        commanded: (n_arms, 6) each controller's commanded task wrench, N and N m.
    """

    jacobian: np.ndarray
    qvel: np.ndarray
    dof_index: np.ndarray
    site_xpos: np.ndarray
    sites: np.ndarray
    commanded: np.ndarray


class EnergyMonitor:
    """Energy in and out (J) per named port: two per arm (controller, environment), then
    the ports other elements own (e.g. a haptic master's), whose powers those elements
    write into :attr:`external_power` every tick.

    Args:
        arm_names: the arms, in order.
        arm_inputs: the arrays the arm ports' powers are computed from.
        external_ports: names of the other ports.
        dt: tick, s.
    """

    def __init__(self, arm_names: Sequence[str], arm_inputs: ArmPortInputs, external_ports: Sequence[str], dt: float) -> None:
        self.dt = float(dt)
        self.ports = tuple(f"{kind}_{name}" for name in arm_names for kind in ("controller", "environment")) + tuple(external_ports)
        self._arm_inputs = arm_inputs
        self.energy = np.zeros((len(self.ports), 2))  # columns: in, out
        self.power = np.zeros(len(self.ports))  # this tick's power per port, W
        self.external_power = self.power[2 * len(arm_names) :]

    def reset(self) -> None:
        self.energy[:] = 0.0

    def tick(self, environment: np.ndarray) -> None:
        """The arm ports' powers from this tick's state and ``environment`` (n_arms, 6), the
        environment wrench at each F/T sensor, then one tick of every port's energy (the
        external ports' powers must already be in :attr:`external_power`)."""
        integrate_arm_ports(*self._arm_inputs, environment, self.power, self.energy, self.dt)

    def report(self) -> dict[str, dict[str, float]]:
        """Energy in, out and net (in - out) per port, J."""
        return {
            p: {"in": float(self.energy[i, 0]), "out": float(self.energy[i, 1]), "net": float(self.energy[i, 0] - self.energy[i, 1])}
            for i, p in enumerate(self.ports)
        }


@kernel
def _integrate(energy: np.ndarray, power: np.ndarray, dt: float) -> None:
    for i in range(power.shape[0]):
        if power[i] >= 0.0:
            energy[i, 0] += power[i] * dt
        else:
            energy[i, 1] -= power[i] * dt


@kernel
def integrate_arm_ports(
    jacobian: np.ndarray, qvel: np.ndarray, dof_index: np.ndarray, site_xpos: np.ndarray, sites: np.ndarray,
    commanded: np.ndarray, environment: np.ndarray, out: np.ndarray, energy: np.ndarray, dt: float,
) -> None:  # fmt: skip
    """:func:`arm_port_powers` into the first ``2 n_arms`` entries of ``out``, then one tick
    of every entry of ``out`` (W) into ``energy`` (one compiled call per tick)."""
    arm_port_powers(jacobian, qvel, dof_index, site_xpos, sites, commanded, environment, out)
    _integrate(energy, out, dt)


@kernel
def arm_port_powers(
    jacobian: np.ndarray, qvel: np.ndarray, dof_index: np.ndarray, site_xpos: np.ndarray, sites: np.ndarray,
    commanded: np.ndarray, environment: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Per arm (W): the controller's wrench on the TCP twist ``J qdot``, and the
    environment's wrench (at the F/T site) on the F/T site's twist. ``sites`` rows:
    (TCP site, F/T site); ``out`` is flat: (controller, environment) per arm, in arm order."""
    twist = np.empty(6)
    for a in range(dof_index.shape[0]):
        for r in range(6):
            v = 0.0
            for c in range(dof_index.shape[1]):
                v += jacobian[a, r, dof_index[a, c]] * qvel[dof_index[a, c]]
            twist[r] = v
        p_ctrl = 0.0
        for r in range(6):
            p_ctrl += commanded[a, r] * twist[r]
        # F/T site velocity: v_ft = v_tcp + w x (p_ft - p_tcp)
        tcp, ft = sites[a, SITE_TCP], sites[a, SITE_FT]
        dx = site_xpos[ft, 0] - site_xpos[tcp, 0]
        dy = site_xpos[ft, 1] - site_xpos[tcp, 1]
        dz = site_xpos[ft, 2] - site_xpos[tcp, 2]
        wx, wy, wz = twist[3], twist[4], twist[5]
        vx = twist[0] + wy * dz - wz * dy
        vy = twist[1] + wz * dx - wx * dz
        vz = twist[2] + wx * dy - wy * dx
        p_env = environment[a, 0] * vx + environment[a, 1] * vy + environment[a, 2] * vz
        p_env += environment[a, 3] * wx + environment[a, 4] * wy + environment[a, 5] * wz
        out[2 * a] = p_ctrl
        out[2 * a + 1] = p_env
