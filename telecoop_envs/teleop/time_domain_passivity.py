"""Time-domain passivity for the haptic channel (``passivity="tdpa"`` or ``"tdpa_er"``).

The haptic channel is a two-port between the master and the replica: at the master it
renders the fed-back wrench ``F_FB`` on the handle (flow: the handle's twist ``v_M``), at
the replica it moves the arm's set-point (flow: the set-point's motion, effort: the
measured wrench ``F_S`` it sends back). With delay this two-port can generate energy. Its
passivity observers and controllers follow Ryu, Kwon and Hannaford (IEEE T-RO 20(2), 2004)
with the delayed, energy-transmitting form of Ryu, Artigas and Preusche (2010) and
Artigas et al. (IEEE T-RO 27(2), 2011):

- each side splits the power into the channel at its port into what comes in and what
  goes out, ``E_in`` and ``E_out`` (J, cumulative);
- each side sends its ``E_in`` to the other with its packets, over the same channel (a
  lost or late packet leaves the older, smaller value: conservative);
- the channel is passive while, on each side, what leaves is at most what entered on the
  other side and has arrived: ``W = E_in(other, received) - E_out >= 0``;
- a passivity controller dissipates the deficit the moment the next tick would make
  ``W`` negative, and exactly that much: at the master a damping on the handle
  (``F_FB' = F_FB - alpha v_M``, impedance causality), at the replica a yield of the
  set-point along the measured wrench (``dx_d' = dx_d + beta F_S``, admittance causality).

Translation and rotation are two ports each (their efforts and flows have different
units). Both sides measure power in the replica's units: at the master, the wrench as the
replica sent it (before the feedback gain ``K_A``) on the handle's twist mapped as the
set-point follows it (times the position scale in translation). The mapping's power gain
(``s / K_A``, 6 in translation with the defaults) is a designed gain, not the channel's: an
undelayed, lossless channel is passive in this account, and the controllers act on what
the delay adds. Per tick the power is sampled as ``F(k) . v(k)``, the effort applied at tick
``k`` on the flow at its start (Ryu et al.), so the TDPA's own account is exact; the
env's passivity observer integrates each tick with the new velocities and differs from
it by O(dt). Without delay the received energies are current and the controllers are
the undelayed TDPA of Ryu, Kwon and Hannaford (the documented fallback, not an error).

Energy reflection (``"tdpa_er"``). In the form above energy can only cross the channel:
what entered at the replica can leave only at the master, and a side's unused margin
stays there for good. With reflection each side keeps at most ``REFLECTION_RESERVE`` of
margin per port and sends the rest back (row ``SIDE_REFLECTED``, transmitted with
``E_in``; the margin is ``E_in(other) + reflected(other) - E_out - reflected``, all as
received), so energy that entered at one port can leave at the same port after a round
trip. A side reflects only energy that entered on the other side (its reflected total
stays within the other side's received ``E_in``): energy coming home is kept, so a
surplus neither side uses does not bounce between them for ever. It stays passive by the
same sum: on each side ``E_out + reflected <= E_in(other) + reflected(other)``, and adding
both sides gives ``E_out(both) <= E_in(both)``. This is the idea behind the
energy-reflection refinement (Artigas et al. 2011; Panzirsch, Ryu and Ferre, Mechatronics
58, 2019, who show the plain network's conservatism) written in this suite's own terms;
the published observer equations were not available to check against, so the reserve
and the return-to-sender rules are this suite's choice. With an infinite reserve it is
``"tdpa"``.

Drift. The replica's set-point is commanded in absolute terms (the anchor plus the
scaled master displacement), so a yield is not remembered: each new packet asks again
for the commanded set-point, and the controller grants it as soon as the margin allows.
That is a drift compensation at its fastest (Artigas et al. recover the drift at a rate
of their choosing). It also means ``SIDE_DISSIPATED`` at the replica counts, tick by tick,
the energy refused: while the set-point stays yielded the same request is refused again,
so that figure is larger than any energy a physical damper would have absorbed.

Not covered: the virtual-force command while the grasp is released (paper eq. 7), which
reaches the replica as a feed-forward wrench, not through these ports.
"""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel

# Rows of a side's state (N_SIDE_ROWS, 2 ports: translation, rotation), J. The first two
# rows are what the side transmits and the next two what it received from the other side
# (its E_in and its reflected energy), so each pair is one contiguous packet payload.
SIDE_IN, SIDE_REFLECTED, SIDE_RECEIVED_IN, SIDE_RECEIVED_REFLECTED, SIDE_OUT, SIDE_DISSIPATED, N_SIDE_ROWS = range(7)
N_PORTS = 2  # translation (components 0-2), rotation (3-5)
ENERGY_PAYLOAD = 2 * N_PORTS  # what a side transmits: E_in per port, then reflected per port
# J per port: the margin a side keeps under "tdpa_er"; the rest is reflected. About the
# energy the replica's set-point spring holds at the IC's 100 N/m and the 4 N thrust of
# drilling wood (F^2 / 2K = 0.08 J), so a side keeps enough for one thrust build-up.
REFLECTION_RESERVE = 0.1


@kernel
def port_margin(side: np.ndarray, p: int) -> float:
    """Port ``p``'s margin ``W = E_in(other) + reflected(other) - E_out - reflected``, J."""
    return side[SIDE_RECEIVED_IN, p] + side[SIDE_RECEIVED_REFLECTED, p] - side[SIDE_OUT, p] - side[SIDE_REFLECTED, p]


@kernel
def master_port_step(side: np.ndarray, feedback: np.ndarray, mapping: np.ndarray, velocity: np.ndarray, dt: float, control: bool) -> None:
    """Before the master's tick (``dt`` s): with ``control``, turn the received wrench
    ``feedback`` (6, N and N m, as the replica sent it) down along the handle's mapped
    twist ``mapping * velocity`` (6, m/s and rad/s, the replica's units) wherever the
    power it would deliver would take the port's ``W`` below zero, in place, by exactly
    the deficit (added to ``side[SIDE_DISSIPATED]``)."""
    if not control:
        return
    for p in range(N_PORTS):
        out = 0.0
        speed2 = 0.0
        for i in range(3 * p, 3 * p + 3):
            flow = mapping[i] * velocity[i]
            out += feedback[i] * flow
            speed2 += flow * flow
        excess = dt * out - port_margin(side, p)
        if out > 0.0 and excess > 0.0 and speed2 > 0.0:
            alpha = excess / (dt * speed2)  # N s/m or N m s/rad: the damping that dissipates it
            for i in range(3 * p, 3 * p + 3):
                feedback[i] -= alpha * mapping[i] * velocity[i]
            side[SIDE_DISSIPATED, p] += excess


@kernel
def master_port_account(
    side: np.ndarray, rendered: np.ndarray, gain: np.ndarray, mapping: np.ndarray, velocity: np.ndarray, dt: float
) -> None:
    """After the master's tick: the energy into the channel at the master's port over the
    tick, in the replica's units: ``-(rendered / gain) . (mapping * velocity) dt`` with
    ``rendered`` the feedback share the motors applied (after their limits), ``gain`` its
    ``K_A`` and ``velocity`` the twist at the tick's start; split into ``SIDE_IN``
    (positive) and ``SIDE_OUT`` (negative)."""
    for p in range(N_PORTS):
        power = 0.0
        for i in range(3 * p, 3 * p + 3):
            if gain[i] > 0.0:
                power -= rendered[i] / gain[i] * mapping[i] * velocity[i]
        if power > 0.0:
            side[SIDE_IN, p] += dt * power
        else:
            side[SIDE_OUT, p] -= dt * power


@kernel
def replica_port_step(side: np.ndarray, wrench: np.ndarray, step: np.ndarray, control: bool) -> bool:
    """The replica's set-point moves by ``step`` (6: m, and a world-frame rotation vector,
    rad) against the measured wrench ``wrench`` (6, N and N m, the environment's on the
    tool): the energy out of the channel is ``-wrench . step``. With ``control``, where it
    would take the port's ``W`` below zero the step yields along the wrench by exactly the
    deficit (in place; added to ``side[SIDE_DISSIPATED]``). Then the energy is accounted.
    Returns whether the step was changed."""
    yielded = False
    for p in range(N_PORTS):
        out = 0.0
        force2 = 0.0
        for i in range(3 * p, 3 * p + 3):
            out -= wrench[i] * step[i]
            force2 += wrench[i] * wrench[i]
        excess = out - port_margin(side, p)
        if control and out > 0.0 and excess > 0.0 and force2 > 0.0:
            beta = excess / force2  # m/N or rad/(N m): the yield that dissipates it
            for i in range(3 * p, 3 * p + 3):
                step[i] += beta * wrench[i]
            side[SIDE_DISSIPATED, p] += excess
            out -= excess
            yielded = True
        if out > 0.0:
            side[SIDE_OUT, p] += out
        else:
            side[SIDE_IN, p] -= out
    return yielded


@kernel
def reflect_surplus(side: np.ndarray, reserve: float) -> None:
    """Energy reflection: the margin above ``reserve`` (J) on each port goes back to the
    other side (added to ``side[SIDE_REFLECTED]``, which travels with ``E_in``), as far as
    it entered there (the reflected total stays within the other side's received ``E_in``)."""
    for p in range(N_PORTS):
        surplus = port_margin(side, p) - reserve
        returnable = side[SIDE_RECEIVED_IN, p] - side[SIDE_REFLECTED, p]
        amount = min(surplus, returnable)
        if amount > 0.0:
            side[SIDE_REFLECTED, p] += amount


@kernel
def port_transmit(side: np.ndarray, reflect: bool, out: np.ndarray) -> None:
    """Reflect the surplus margin (with ``reflect``), then write what the side transmits
    into ``out`` (ENERGY_PAYLOAD,), J: ``E_in`` per port, then the reflected energy per port."""
    if reflect:
        reflect_surplus(side, REFLECTION_RESERVE)
    for p in range(N_PORTS):
        out[p] = side[SIDE_IN, p]
        out[N_PORTS + p] = side[SIDE_REFLECTED, p]


@kernel
def port_receive(side: np.ndarray, transmitted: np.ndarray) -> None:
    """The other side's transmitted energies (ENERGY_PAYLOAD,) as they arrived: its
    ``E_in``, then its reflected energy, per port."""
    for p in range(N_PORTS):
        side[SIDE_RECEIVED_IN, p] = transmitted[p]
        side[SIDE_RECEIVED_REFLECTED, p] = transmitted[N_PORTS + p]


class PortObserver:
    """One side's passivity observer (and, with ``control``, controller) over the
    translation and rotation ports: packed state ``side`` (N_SIDE_ROWS, 2), J. With
    ``reflect`` (only with ``control``) the margin above :data:`REFLECTION_RESERVE` is
    reflected to the other side at :meth:`transmit`."""

    def __init__(self, control: bool, reflect: bool = False) -> None:
        if reflect and not control:
            raise ValueError("energy reflection needs the passivity controllers (control=True)")
        self.control = control
        self.reflect = reflect
        self.side = np.zeros((N_SIDE_ROWS, N_PORTS))

    @classmethod
    def for_mode(cls, passivity: str) -> PortObserver:
        """The observer a channel's ``passivity`` mode ("none", "tdpa", "tdpa_er") asks for."""
        return cls(control=passivity in ("tdpa", "tdpa_er"), reflect=passivity == "tdpa_er")

    def reset(self) -> None:
        self.side[:] = 0.0

    def transmit(self, out: np.ndarray) -> None:
        """Reflect the surplus margin (with ``reflect``), then write what this side
        transmits into ``out`` (ENERGY_PAYLOAD,), J: ``E_in`` per port, then the reflected
        energy per port (both non-decreasing, so a lost or late packet errs on the safe
        side). Once per tick, before the side's packet is sampled."""
        port_transmit(self.side, self.reflect, out)

    def receive(self, transmitted: np.ndarray) -> None:
        """The other side's transmitted energies (ENERGY_PAYLOAD,) as they arrived (held
        while no packet arrives): its ``E_in``, then its reflected energy, per port."""
        port_receive(self.side, transmitted)

    @property
    def margin(self) -> np.ndarray:
        """(2,) ``W = E_in(other, received) - E_out - reflected``, J: >= 0 while the channel
        is passive here."""
        s = self.side
        return s[SIDE_RECEIVED_IN] + s[SIDE_RECEIVED_REFLECTED] - s[SIDE_OUT] - s[SIDE_REFLECTED]

    def report(self) -> dict[str, list[float]]:
        s = self.side
        return {
            "energy_in_J": s[SIDE_IN].tolist(),
            "energy_out_J": s[SIDE_OUT].tolist(),
            "received_J": (s[SIDE_RECEIVED_IN] + s[SIDE_RECEIVED_REFLECTED]).tolist(),
            "margin_J": self.margin.tolist(),
            "dissipated_J": s[SIDE_DISSIPATED].tolist(),
            "reflected_J": s[SIDE_REFLECTED].tolist(),
        }
