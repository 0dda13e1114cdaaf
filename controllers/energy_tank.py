"""Variable impedance made passive by an energy tank (Ferraguti, Secchi and Fantuzzi,
"A tank-based approach to impedance control with variable stiffness", ICRA 2013; and
Ferraguti et al., IEEE T-RO 31(2), 2015), with the FIC's stiffness as its schedule.

The controller's spring is split into a constant part ``K_min`` and a variable part
``K'(t) >= 0``. The constant part is an ordinary, passive spring. The variable part does
not store energy as a spring would. Its power flows through a tank, a virtual storage
with state ``x_t`` and energy ``T = x_t^2 / 2`` (J):

    dT/dt = sigma P_D - P_v,     P_D = u^T D u,     P_v = F_v^T (-de/dt)

``P_D`` is the power the task-space damping dissipates (``u`` the velocity it damps:
``xdot``, or ``xdot - xdot_d`` with velocity-error damping). ``sigma = 1`` while ``T`` is
below its bound ``T_max``, else 0. ``P_v`` is the power the variable force ``F_v = K'(t)
e`` delivers into the robot as the error moves (W): ``-de/dt`` is ``xdot - xdot_d`` on
translation and the rotation vector's rate on rotation, where the variable torque is
mapped onto SO(3) as the constant part's (:mod:`controllers.impedance`). The tank
pays for every joule the variable part hands out, so the controller as a whole (springs
plus tank) never returns more than the damping has dissipated plus what the tank held at
the start. While ``T`` is at its floor ``T_min`` the variable part is off (Ferraguti's
``w = 0``), and the controller is the constant impedance ``K_min e - D xdot``.

Discrete time (1 kHz), per arm and tick, in this order:

1. the variable force is what the schedule asks for;
2. if ``T <= T_min`` it is switched off; else, if paying ``dt P_v`` would take ``T``
   below ``T_min``, it is scaled by ``alpha = (T - T_min) / (dt P_v)``, so that the tank
   lands on the floor exactly (a guard the continuous-time law does not need);
3. ``T <- min(T_max, T - dt alpha P_v + sigma dt P_D)``. Energy returned above the bound
   is dropped, which only dissipates.

So ``T_min <= T <= T_max`` holds at every tick, by construction.

The schedule: the FIC as a VIC. ``K_min`` is the FIC's constant stiffness ``K_zeta`` (the
IC's), so an empty tank gives exactly the IC. (Under ``action_mode="via_point_impedance"``
the operator commands ``K_zeta``, and ``K_min`` is the lowest stiffness it may command:
all commanded stiffness above it passes through the tank too.) The variable part is the
difference between the FIC's force, as the paper prints the law (its phase rule and
``e_max``, without the suite's passive energy account, since the tank replaces it), and
``K_min e``:

- during divergence it is the FIC's ``K_nu(e) e`` exactly, so the VIC's force equals the
  FIC's on every growing error;
- during convergence the FIC's field ``K_conv (e - e_max/2)`` pulls toward the target
  harder than ``K_zeta e`` near ``e_max``, and there the VIC matches it. Below about
  ``e_max/2`` the FIC brakes, pushing away from the target. A VIC cannot do that: its
  stiffness ``K_zeta + K'`` with ``K' >= 0`` always pulls toward the set-point. Where the
  FIC's force is below ``K_zeta e``, the VIC gives ``K_zeta e`` (``K' = 0``). This is as
  close to the FIC's free-space force profile as a positive variable stiffness gets;
- the spring force is capped at ``F_max``, like the FIC's, where ``K_zeta e`` alone is below it.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.compiled import kernel
from controllers.fic import AXIS_F_MAX, fic_packed_axis_update

# Entries of the per-arm tank state (n_arms, N_TANK_ROWS).
TANK_ENERGY, TANK_SCALE, TANK_VARIABLE_POWER, TANK_DISSIPATED_POWER, N_TANK_ROWS = range(5)
# Entries of the tank parameters (N_TANK_PARAMS,): bound, floor (J), tick (s).
TANK_BOUND, TANK_FLOOR, TANK_DT, N_TANK_PARAMS = range(4)


@kernel
def scheduled_variable_force(
    e: float, rate: float, e_max: float, phase: int, axis: np.ndarray, i: int, continuous: bool, k_min: float
) -> tuple[float, float, int]:
    """The variable part of axis ``i``'s spring force that the FIC schedule asks for beyond
    the constant part ``k_min e`` (N or N m; the sign of ``e``, or 0), and the FIC phase
    state it updates ``(e_max, phase)``. ``e`` is the error (m or rad), ``rate`` its rate
    (m/s or rad/s); ``axis`` the arm's packed FIC parameters."""
    f_fic, e_max, phase = fic_packed_axis_update(e, rate, e_max, phase, axis, i, continuous, False)
    constant = k_min * e
    variable = f_fic - constant
    if variable * e <= 0.0:  # K' >= 0: the variable part only ever adds stiffness
        return 0.0, e_max, phase
    cap = max(axis[AXIS_F_MAX, i] - abs(constant), 0.0)  # |K_zeta e + F_v| <= max(F_max, |K_zeta e|)
    if abs(variable) > cap:
        variable = math.copysign(cap, variable)
    return variable, e_max, phase


@kernel
def tank_step(
    a: int, variable: np.ndarray, port_velocity: np.ndarray, damped_velocity: np.ndarray, damping: np.ndarray,
    tank: np.ndarray, params: np.ndarray,
) -> None:  # fmt: skip
    """One tick of arm ``a``'s tank: scales its variable forces ``variable`` (6,) in place
    by what the tank can pay (module docstring) and updates ``tank[a]``.

    ``variable`` is per axis of the error's coordinates (N, and N m per rad of the rotation
    vector) and ``port_velocity`` (6,) is the rate at which the robot moves along them,
    ``-de/dt`` (m/s, rad/s: ``xdot - xdot_d`` on translation, the rotation vector's rate
    on rotation, :mod:`controllers.impedance`), so that their product is the power the
    variable part delivers. ``damped_velocity`` (6,) is the velocity the damping
    matrix ``damping`` (6, 6) acts on (the tool twist, or its error to the set-point's)."""
    dt = params[TANK_DT]
    floor = params[TANK_FLOOR]
    energy = tank[a, TANK_ENERGY]
    demand = 0.0
    dissipated = 0.0
    for i in range(6):
        demand += variable[i] * port_velocity[i]
        for j in range(6):
            dissipated += damped_velocity[i] * damping[i, j] * damped_velocity[j]
    scale = 1.0
    if energy <= floor:
        scale = 0.0
    elif demand > 0.0 and energy - dt * demand < floor:
        scale = (energy - floor) / (dt * demand)
    for i in range(6):
        variable[i] *= scale
    fill = dt * dissipated if energy < params[TANK_BOUND] else 0.0
    energy = min(params[TANK_BOUND], energy - dt * scale * demand + fill)
    tank[a, TANK_ENERGY] = max(energy, floor)  # round-off only: the scale lands on the floor
    tank[a, TANK_SCALE] = scale
    tank[a, TANK_VARIABLE_POWER] = scale * demand
    tank[a, TANK_DISSIPATED_POWER] = dissipated
