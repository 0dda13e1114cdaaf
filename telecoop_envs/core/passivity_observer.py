"""Time-domain passivity observer on the loop's ports (Hannaford and Ryu, IEEE T-RO 2002).

Per port the observer integrates, every tick, the power flowing *into* the element named
by the port, from the efforts actually applied (torques after the controller's clamps)
and the measured flows: ``E(n) = sum_k P_in(k) dt`` (J since reset). It runs after each
physics step: the efforts are the step's, held over the tick, and the velocities the
step's new ones, with which the integrator moves the joints (``q' = q + dt v'``), so each
term is the work done over the tick. An element that
starts at rest is passive while ``E(n) >= 0``. It may store energy and give it back, but
never more than it took in. A negative ``E(n)`` shows where energy is generated. The
report gives ``E``, its running minimum and whether the port has stayed passive.

Ports, each as "energy into ...":

- ``controller_<arm>``: the arm's impedance controller as a two-port between the robot
  and its reference. Robot side: ``-(tau - tau_bias - J^T F_ff) . qdot``, the applied
  joint torque less the gravity and Coriolis compensation (whose work only cancels
  gravity's) and less the feed-forward wrench. Reference side: ``F_ref . xdot_d``, the
  controller's effort on its set-point as the controller itself reports it
  (``TaskSpaceImpedanceController.reference_effort``: the stiffness, and the damping where
  it acts on the velocity error; the OSC's own ``Lambda`` terms), on the moving set-point,
  with ``xdot_d`` the set-point's actual motion over the tick (its change since the last
  tick, so a set-point that jumps, as a sampled channel delivers it, is counted too). At
  perfect tracking both sides are zero but for the dissipation of a damping on the tool's
  own velocity;
- ``reference_<arm>``: whatever drives that set-point (the via-point path, or the
  channel's replica port in haptic mode): ``-(F_ref . xdot_d + F_ff . J qdot)``. An
  operator who moves the set-point is an energy source: this port goes negative;
- ``environment_<arm>``: the world the tool touches, ``-F_env . v`` at the F/T site
  (``F_env``: the environment's wrench on the tool);
- in haptic mode ``hand``, ``master_she`` and ``channel_master``: the operator's hand
  (an energy source), FIC_SHE, and the channel at the master's port (the fed-back wrench
  rendered on the handle), each ``-(wrench on the handle) . v_master``.

What the robot side leaves out: the dynamics compensation ``tau_bias`` (gravity plus
Coriolis, MuJoCo's ``qfrc_bias``). Gravity's share only trades with the potential
energy. The Coriolis share does work, ``qdot . c(q, qdot)``, which grows with the cube of
the speed: about 10 % of the arms' kinetic energy in fast free-space reaching. The tared
F/T sensor also sees each tool's own inertia, so in free space the environment port
carries the tool's kinetic energy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from controllers.so3 import orientation_error_into
from controllers.state import REF_POSITION, REF_ROTATION, REF_WRENCH

# Columns of ArmPortInputs.sites (n_arms, 2).
SITE_TCP, SITE_FT = 0, 1
# The ports of each arm, in this order.
ARM_PORTS = ("controller", "reference", "environment")
PORT_CONTROLLER, PORT_REFERENCE, PORT_ENVIRONMENT, N_ARM_PORTS = range(4)
# A port whose energy dips below this (J) has generated energy (round-off stays far below).
PASSIVITY_TOLERANCE = 1e-9


class ArmPortInputs(NamedTuple):
    """The arrays the arm ports' powers are computed from (views, refreshed in place).

    Attributes:
        jacobian: (n_arms, 6, nv) world-aligned TCP Jacobians.
        qvel: (nv,) joint velocities, rad/s.
        bias: (nv,) gravity and Coriolis forces the controller compensates, N m.
        dof_index: (n_arms, 7) each arm's joints in ``qvel`` and the Jacobian.
        site_xpos: (nsite, 3) site positions, world frame, m.
        sites: (n_arms, 2) rows of each arm's TCP site and F/T site (``SITE_*``).
        torque: (n_arms, 7) the torques applied, after the controller's clamps, N m.
        reference_effort: (n_arms, 6) each controller's effort on its set-point, N and N m
            (``TaskSpaceImpedanceController.reference_effort``).
        reference: (n_arms, REFERENCE_SIZE) the references the controllers follow.
    """

    jacobian: np.ndarray
    qvel: np.ndarray
    bias: np.ndarray
    dof_index: np.ndarray
    site_xpos: np.ndarray
    sites: np.ndarray
    torque: np.ndarray
    reference_effort: np.ndarray
    reference: np.ndarray


class PassivityObserver:
    """Observed energy (J) per named port: three per arm (``ARM_PORTS``), then the ports
    other elements own (e.g. a haptic master's), whose powers those elements write into
    :attr:`external_power` every tick.

    Args:
        arm_names: the arms, in order.
        arm_inputs: the arrays the arm ports' powers are computed from.
        external_ports: names of the other ports.
        dt: tick, s.
    """

    def __init__(self, arm_names: Sequence[str], arm_inputs: ArmPortInputs, external_ports: Sequence[str], dt: float) -> None:
        self.dt = float(dt)
        self.ports = tuple(f"{kind}_{name}" for name in arm_names for kind in ARM_PORTS) + tuple(external_ports)
        self._arm_inputs = arm_inputs
        self.energy = np.zeros(len(self.ports))  # into each element since reset, J
        self.minimum = np.zeros(len(self.ports))  # running minimum of energy, J
        self.power = np.zeros(len(self.ports))  # this tick's power into each element, W
        self.external_power = self.power[N_ARM_PORTS * len(arm_names) :]
        self._previous_reference = arm_inputs.reference.copy()  # the set-points one tick ago

    def reset(self) -> None:
        """Zero every port's energy; the set-points as they are now start the next tick."""
        self.energy[:] = 0.0
        self.minimum[:] = 0.0
        self._previous_reference[:] = self._arm_inputs.reference

    def tick(self, environment: np.ndarray) -> None:
        """The arm ports' powers from this tick's state and ``environment`` (n_arms, 6), the
        environment wrench at each F/T sensor, then one tick of every port (the external
        ports' powers must already be in :attr:`external_power`)."""
        self.tick_call(environment)()

    def tick_call(self, environment: np.ndarray) -> KernelCall:
        """The kernel call of :meth:`tick`, reading ``environment`` in place each time."""
        arguments = (*self._arm_inputs, environment, self._previous_reference, self.power, self.energy, self.minimum, self.dt)
        return KernelCall(observe_ports, arguments)

    def report(self) -> dict[str, dict[str, float | bool]]:
        """Per port: ``energy`` into the element since reset and its running ``minimum``
        (J), and whether it stayed ``passive`` (the minimum never below -1e-9 J)."""
        return {
            p: {
                "energy": float(self.energy[i]),
                "minimum": float(self.minimum[i]),
                "passive": bool(self.minimum[i] >= -PASSIVITY_TOLERANCE),
            }
            for i, p in enumerate(self.ports)
        }


@kernel
def integrate_ports(power: np.ndarray, energy: np.ndarray, minimum: np.ndarray, dt: float) -> None:
    """One tick of the observer: ``E += P dt`` per port, and its running minimum."""
    for i in range(power.shape[0]):
        energy[i] += power[i] * dt
        minimum[i] = min(minimum[i], energy[i])


@kernel
def observe_ports(
    jacobian: np.ndarray, qvel: np.ndarray, bias: np.ndarray, dof_index: np.ndarray, site_xpos: np.ndarray,
    sites: np.ndarray, torque: np.ndarray, reference_effort: np.ndarray, reference: np.ndarray,
    environment: np.ndarray, previous: np.ndarray, power: np.ndarray, energy: np.ndarray, minimum: np.ndarray, dt: float,
) -> None:  # fmt: skip
    """:func:`arm_port_powers` into the arm entries of ``power``, then one tick of every
    port (one compiled call per tick); ``previous`` (the last tick's references) is
    updated to this tick's."""
    arm_port_powers(
        jacobian, qvel, bias, dof_index, site_xpos, sites, torque, reference_effort, reference, environment, previous, dt, power
    )
    integrate_ports(power, energy, minimum, dt)
    previous[:] = reference


@kernel
def arm_port_powers(
    jacobian: np.ndarray, qvel: np.ndarray, bias: np.ndarray, dof_index: np.ndarray, site_xpos: np.ndarray,
    sites: np.ndarray, torque: np.ndarray, reference_effort: np.ndarray, reference: np.ndarray,
    environment: np.ndarray, previous: np.ndarray, dt: float, out: np.ndarray,
) -> None:  # fmt: skip
    """Per arm (W, into each element): controller (robot side and reference side),
    reference driver and environment, written to ``out`` at ``N_ARM_PORTS * arm +
    PORT_*`` (see the module docstring)."""
    twist = np.empty(6)
    setpoint_rate = np.empty(6)
    R_d = np.empty((3, 3))
    R_previous = np.empty((3, 3))
    turn = np.empty(3)
    for a in range(dof_index.shape[0]):
        # the set-point's motion over the tick: translation, and the rotation vector of R_d R_prev^T
        for r in range(3):
            setpoint_rate[r] = (reference[a, REF_POSITION + r] - previous[a, REF_POSITION + r]) / dt
            for c in range(3):
                R_d[r, c] = reference[a, REF_ROTATION + 3 * r + c]
                R_previous[r, c] = previous[a, REF_ROTATION + 3 * r + c]
        orientation_error_into(R_d, R_previous, turn)
        for r in range(3):
            setpoint_rate[3 + r] = turn[r] / dt
        for r in range(6):
            v = 0.0
            for c in range(dof_index.shape[1]):
                v += jacobian[a, r, dof_index[a, c]] * qvel[dof_index[a, c]]
            twist[r] = v
        robot_side = 0.0
        for c in range(dof_index.shape[1]):
            dof = dof_index[a, c]
            robot_side -= (torque[a, c] - bias[dof]) * qvel[dof]
        feed_forward, setpoint = 0.0, 0.0
        for r in range(6):
            f_ff = reference[a, REF_WRENCH + r]
            feed_forward += f_ff * twist[r]
            setpoint += reference_effort[a, r] * setpoint_rate[r]
        # F/T site velocity: v_ft = v_tcp + w x (p_ft - p_tcp)
        tcp, ft = sites[a, SITE_TCP], sites[a, SITE_FT]
        dx = site_xpos[ft, 0] - site_xpos[tcp, 0]
        dy = site_xpos[ft, 1] - site_xpos[tcp, 1]
        dz = site_xpos[ft, 2] - site_xpos[tcp, 2]
        wx, wy, wz = twist[3], twist[4], twist[5]
        vx = twist[0] + wy * dz - wz * dy
        vy = twist[1] + wz * dx - wx * dz
        vz = twist[2] + wx * dy - wy * dx
        delivered = environment[a, 0] * vx + environment[a, 1] * vy + environment[a, 2] * vz
        delivered += environment[a, 3] * wx + environment[a, 4] * wy + environment[a, 5] * wz
        row = N_ARM_PORTS * a
        out[row + PORT_CONTROLLER] = robot_side + feed_forward + setpoint
        out[row + PORT_REFERENCE] = -(setpoint + feed_forward)
        out[row + PORT_ENVIRONMENT] = -delivered
