"""The haptic coupling's 1 kHz tick as compiled kernels over packed arrays.

:class:`~telecoop_envs.teleop.haptic_coupling.HapticTeleoperation` keeps its state in the
arrays laid out here (named indices below) and runs each tick through these kernels, in
the env's Python loop and inside its compiled loop alike, so both give the same bits:

- :func:`feedback_half`: the replica's measured wrench and its port's energies into the
  feedback channel, and what the master receives from it;
- :func:`master_before` and :func:`master_after`: the master's half around the device's
  own tick (the hand's interpolated target, the master port's passivity controller and
  account, the command payload); :func:`simulated_master` runs them around the simulated
  Sigma.7 (:func:`~telecoop_envs.teleop.haptic_master.held_device_tick`), while a person's
  device is read in Python between them;
- :func:`replica_half`: the newest master state the command channel delivers becomes the
  replica's set-point (paper eqs. 6 and 7), yielding where the replica port's passivity
  controller asks;
- :func:`write_reference`: the set-point into the controllers' reference, while the
  master drives its arm;
- :func:`coupling_tick`: all of these for the simulated master, the kernel the compiled
  loop runs, with :func:`port_powers` for the passivity observer.

Units: m, rad, s, N, N m, J; poses and wrenches in the world frame (the device frame is
aligned with it).
"""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel
from controllers.so3 import clip_tilt_into, matmul3_into, norm3, orientation_error_into, rotvec_to_matrix_into
from controllers.state import REF_POSITION, REF_ROTATION, REF_TWIST, REF_WRENCH
from telecoop_envs.teleop.channel import I_HELD_SENT, channel_receive, channel_send_if_due
from telecoop_envs.teleop.haptic_master import (
    DOF_FEEDBACK,
    ROW_POSITION,
    ROW_VELOCITY,
    W_FEEDBACK,
    W_HAND,
    W_SHE,
    grasp_is_pressed,
    held_device_tick,
)
from telecoop_envs.teleop.time_domain_passivity import (
    ENERGY_PAYLOAD,
    master_port_account,
    master_port_step,
    port_receive,
    port_transmit,
    replica_port_step,
)

# The command payload: master pose (6), velocity (6), grasp pressed (1), tool (1), then the
# master side's transmitted channel energies; the feedback payload: the wrench (6), then the
# replica side's.
CMD_POSE, CMD_VELOCITY, CMD_PRESSED, CMD_TOOL, CMD_ENERGY = 0, 6, 12, 13, 14
COMMAND_SIZE = CMD_ENERGY + ENERGY_PAYLOAD
FB_WRENCH, FB_ENERGY = 0, 6
FEEDBACK_SIZE = FB_ENERGY + ENERGY_PAYLOAD

# Entries of the integer state (N_INTS,).
(
    H_TICK,  # the next tick the coupling runs
    H_STEP_START,  # first tick of the env step (the hand's interpolation)
    H_STEP_TICKS,  # ticks of the env step
    H_SQUEEZE,  # the finger closes the master's grasp (1) this step
    H_PRESSED,  # the grasp as the replica last received it
    H_DRIVEN_BY,  # send tick of the master state the set-point follows
    H_DRIVES,  # the master commands its arm (0 while another source does, shared mode)
    H_STALE,  # a remote master's link has gone quiet: hold, push nothing
    H_ARM,  # the replica arm the master drives
    H_MASTER_CONTROL,  # the passivity controllers run at the master's port (1) ...
    H_REPLICA_CONTROL,  # ... and at the replica's
    H_MASTER_REFLECT,  # energy reflection at the master's port (1) ...
    H_REPLICA_REFLECT,  # ... and at the replica's
    H_RAN_EARLY,  # this tick's work ran already, from Python (see coupling_tick)
    N_INTS,
) = range(15)
# Entries of the float state (N_FLOATS,).
(
    HF_DT,  # tick, s
    HF_SCALE,  # replica displacement per master displacement
    HF_MAX_SPEED,  # the set-point's speed limit, m/s
    HF_MAX_ANGULAR_SPEED,  # ... rad/s
    HF_MAX_TILT,  # the set-point's largest tilt from the nominal orientation, rad
    HF_TOOL_BUTTON,  # the simulated hand's tool button this step (+1 pressed, -1 not)
    HF_RECEIVED_TOOL,  # the tool command as the replica last received it
    N_FLOATS,
) = range(8)
# Rows of the 6-vectors (N_VECTORS, 6).
(
    V_HAND_FROM,  # the hand's target at the step's start (device frame)
    V_HAND_TO,  # ... at its end
    V_HAND_RATE,  # its rate over the step
    V_HAND_POSE,  # ... and where it is this tick
    V_TWIST_AT_TICK,  # the master's twist at the tick's start
    V_RENDERED,  # the received wrench after the master port's passivity controller
    V_FLOW_MAP,  # the set-point's twist per master twist (the position scale, then 1)
    V_VIRTUAL_K,  # K_c: the virtual force per master displacement with the grasp released
    V_ANCHOR_MASTER,  # the master pose when the grasp closed
    V_RECEIVED_WRENCH,  # the replica's wrench as the master received it
    V_TWIST,  # the set-point's twist (the reference's)
    V_FEEDFORWARD,  # eq. 7's virtual force (the reference's wrench)
    V_LAST_POSE,  # the newest master pose received at the replica
    V_STEP,  # the set-point's move this tick (position, rotation vector)
    N_VECTORS,
) = range(15)
# Rows of the points (N_POINTS, 3), world frame, m.
P_HELD, P_ANCHOR, P_LOW, P_HIGH, N_POINTS = range(5)  # the set-point, its anchor, the arm's box
# Matrices (N_FRAMES, 3, 3), world frame.
R_HELD, R_ANCHOR, R_NOMINAL, N_FRAMES = range(4)  # the set-point, its anchor, the nominal tool orientation


@kernel
def feedback_half(
    ints: np.ndarray, feedback: np.ndarray, replica_side: np.ndarray, replica_wrench: np.ndarray,
    fb_ints: np.ndarray, fb_floats: np.ndarray, fb_draws: np.ndarray, fb_slots: np.ndarray, fb_payloads: np.ndarray,
    fb_held: np.ndarray,
) -> None:  # fmt: skip
    """The replica's ``replica_wrench`` (6) and its port's transmitted energies into the
    feedback channel at this tick; ``fb_held`` is then what the master receives."""
    tick = ints[H_TICK]
    feedback[FB_WRENCH : FB_WRENCH + 6] = replica_wrench
    port_transmit(replica_side, ints[H_REPLICA_REFLECT] == 1, feedback[FB_ENERGY:])
    channel_send_if_due(fb_ints, fb_floats, fb_draws, fb_slots, fb_payloads, tick, feedback)
    channel_receive(fb_ints, fb_slots, fb_payloads, fb_held, tick)


@kernel
def master_before(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, master_side: np.ndarray, received: np.ndarray,
    master_velocity: np.ndarray, position_mode: bool,
) -> None:  # fmt: skip
    """The master's half before its device ticks: take the ``received`` feedback payload,
    move the hand's target along the step, and (in ``position_mode``, the grasp pressed:
    the ports carry the position channel) let the port's passivity controller turn the
    wrench to render (``V_RENDERED``) down along the master's twist ``master_velocity``."""
    vectors[V_RECEIVED_WRENCH] = received[FB_WRENCH : FB_WRENCH + 6]
    port_receive(master_side, received[FB_ENERGY:])
    alpha = min(1.0, (ints[H_TICK] - ints[H_STEP_START] + 1) / ints[H_STEP_TICKS])
    for i in range(6):
        vectors[V_HAND_POSE, i] = alpha * (vectors[V_HAND_TO, i] - vectors[V_HAND_FROM, i]) + vectors[V_HAND_FROM, i]
        vectors[V_TWIST_AT_TICK, i] = master_velocity[i]
        vectors[V_RENDERED, i] = vectors[V_RECEIVED_WRENCH, i]
    if position_mode:
        master_port_step(
            master_side, vectors[V_RENDERED], vectors[V_FLOW_MAP], vectors[V_TWIST_AT_TICK], floats[HF_DT], ints[H_MASTER_CONTROL] == 1
        )


@kernel
def master_after(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, master_side: np.ndarray, command: np.ndarray,
    pose: np.ndarray, velocity: np.ndarray, pressed: bool, tool: float, rendered: np.ndarray, gain: np.ndarray,
    position_mode: bool,
) -> None:  # fmt: skip
    """The master's half after its device ticked: account the energy its motors' feedback
    share ``rendered`` (with gain ``gain``) put into the channel, then fill the command
    payload from its ``pose``, ``velocity``, grasp ``pressed`` and ``tool``."""
    if position_mode:
        master_port_account(master_side, rendered, gain, vectors[V_FLOW_MAP], vectors[V_TWIST_AT_TICK], floats[HF_DT])
    command[CMD_POSE : CMD_POSE + 6] = pose
    command[CMD_VELOCITY : CMD_VELOCITY + 6] = velocity
    command[CMD_PRESSED] = 1.0 if pressed else 0.0
    command[CMD_TOOL] = tool
    port_transmit(master_side, ints[H_MASTER_REFLECT] == 1, command[CMD_ENERGY:])


@kernel
def simulated_master(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, master_side: np.ndarray, received: np.ndarray,
    command: np.ndarray, device_state: np.ndarray, hand_target: np.ndarray, device_params: np.ndarray,
    device_scalars: np.ndarray, she_axis: np.ndarray, she_continuous: bool, she_passive: bool, she_state: np.ndarray,
    device_wrenches: np.ndarray,
) -> None:  # fmt: skip
    """The master's half of a tick with the simulated hand and Sigma.7: :func:`master_before`,
    the device's tick under ``F_M = FIC_SHE + K_A F_FB``, :func:`master_after`."""
    position_mode = grasp_is_pressed(device_state, device_params)
    velocity = device_state[ROW_VELOCITY, :6]
    master_before(ints, floats, vectors, master_side, received, velocity, position_mode)
    held_device_tick(
        device_state, hand_target, vectors[V_HAND_POSE], vectors[V_HAND_RATE], ints[H_SQUEEZE] == 1, vectors[V_RENDERED],
        device_params, device_scalars, she_axis, she_continuous, she_passive, she_state, device_wrenches,
    )  # fmt: skip
    pressed = grasp_is_pressed(device_state, device_params)
    master_after(
        ints, floats, vectors, master_side, command, device_state[ROW_POSITION, :6], velocity, pressed, floats[HF_TOOL_BUTTON],
        device_wrenches[W_FEEDBACK], device_params[DOF_FEEDBACK, :6], position_mode,
    )  # fmt: skip


@kernel
def _follow_master(
    floats: np.ndarray, vectors: np.ndarray, points: np.ndarray, frames: np.ndarray, pose: np.ndarray, elapsed: float
) -> None:
    """Move the held set-point toward the mapped master ``pose`` (eq. 6), at most at the
    speed limits over ``elapsed`` s: inside the arm's box widened to the anchor (an arm
    that starts outside is not yanked in), within the tilt range widened to the anchor's
    (clutching lets the master ratchet the orientation without bound)."""
    held, anchor, scale = points[P_HELD], points[P_ANCHOR], floats[HF_SCALE]
    move = np.empty(3)
    for i in range(3):
        candidate = anchor[i] + scale * (pose[i] - vectors[V_ANCHOR_MASTER, i])
        low, high = min(points[P_LOW, i], anchor[i]), max(points[P_HIGH, i], anchor[i])
        move[i] = min(max(candidate, low), high) - held[i]
    reach = floats[HF_MAX_SPEED] * elapsed
    distance = norm3(move)
    shrink = 1.0 if distance <= reach else reach / distance
    for i in range(3):
        held[i] += move[i] * shrink
    master_now, master_anchor, relative, target = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    rotvec_to_matrix_into(pose[3:6], master_now)
    rotvec_to_matrix_into(vectors[V_ANCHOR_MASTER, 3:6], master_anchor)
    matmul3_into(master_now, master_anchor.T, relative)
    matmul3_into(relative, frames[R_ANCHOR], target)
    turn = np.empty(3)
    orientation_error_into(target, frames[R_HELD], turn)
    reach = floats[HF_MAX_ANGULAR_SPEED] * elapsed
    angle = norm3(turn)
    if angle > reach:
        for i in range(3):
            turn[i] *= reach / angle
    anchor_tilt = np.empty(3)
    orientation_error_into(frames[R_ANCHOR], frames[R_NOMINAL], anchor_tilt)
    bound = max(floats[HF_MAX_TILT], norm3(anchor_tilt))
    turned = np.empty((3, 3))
    rotvec_to_matrix_into(turn, target)
    matmul3_into(target, frames[R_HELD], turned)
    clip_tilt_into(turned, frames[R_NOMINAL], bound, frames[R_HELD])


@kernel
def update_setpoint(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, points: np.ndarray, frames: np.ndarray,
    replica_side: np.ndarray, command: np.ndarray, elapsed: float, replica_wrench: np.ndarray,
) -> None:  # fmt: skip
    """The replica's set-point from a received master state ``command`` (paper eqs. 6
    and 7); ``elapsed`` (s) since the previous one bounds the set-point's move, and the
    replica port's passivity controller may make it yield along the measured
    ``replica_wrench``. Pressed: follow the mapped master pose, anchored where the grasp
    closed; released: hold, with the virtual force ``K_c x_M``."""
    pose, velocity = command[CMD_POSE : CMD_POSE + 6], command[CMD_VELOCITY : CMD_VELOCITY + 6]
    pressed = command[CMD_PRESSED] > 0.5
    floats[HF_RECEIVED_TOOL] = command[CMD_TOOL]
    vectors[V_LAST_POSE] = pose
    if ints[H_DRIVES] == 0:
        ints[H_PRESSED] = pressed
        return
    if pressed and ints[H_PRESSED] == 0:  # clutch in: anchor master and replica here
        vectors[V_ANCHOR_MASTER] = pose
        points[P_ANCHOR] = points[P_HELD]
        frames[R_ANCHOR] = frames[R_HELD]
    ints[H_PRESSED] = pressed
    if not pressed:
        for i in range(6):
            vectors[V_TWIST, i] = 0.0
            vectors[V_FEEDFORWARD, i] = vectors[V_VIRTUAL_K, i] * pose[i]
        return
    start_position, start_rotation = points[P_HELD].copy(), frames[R_HELD].copy()
    _follow_master(floats, vectors, points, frames, pose, elapsed)
    step = vectors[V_STEP]
    for i in range(3):
        step[i] = points[P_HELD, i] - start_position[i]
    orientation_error_into(frames[R_HELD], start_rotation, step[3:6])
    if replica_port_step(replica_side, replica_wrench, step, ints[H_REPLICA_CONTROL] == 1):
        for i in range(3):
            points[P_HELD, i] = start_position[i] + step[i]
        turn = np.empty((3, 3))
        rotvec_to_matrix_into(step[3:6], turn)
        matmul3_into(turn, start_rotation, frames[R_HELD])
    scale = floats[HF_SCALE]
    for i in range(6):
        vectors[V_TWIST, i] = (scale if i < 3 else 1.0) * velocity[i]
        vectors[V_FEEDFORWARD, i] = 0.0


@kernel
def replica_half(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, points: np.ndarray, frames: np.ndarray,
    replica_side: np.ndarray, replica_wrench: np.ndarray, cmd_ints: np.ndarray, cmd_slots: np.ndarray,
    cmd_payloads: np.ndarray, cmd_held: np.ndarray,
) -> None:  # fmt: skip
    """The replica's half of a tick: the newest command the channel delivers sets the
    set-point; with a stale remote link it holds and pushes nothing."""
    tick = ints[H_TICK]
    channel_receive(cmd_ints, cmd_slots, cmd_payloads, cmd_held, tick)
    port_receive(replica_side, cmd_held[CMD_ENERGY:])
    held_since = cmd_ints[I_HELD_SENT]
    if held_since != ints[H_DRIVEN_BY]:  # a newer master state arrived
        elapsed = (held_since - ints[H_DRIVEN_BY]) * floats[HF_DT]
        ints[H_DRIVEN_BY] = held_since
        update_setpoint(ints, floats, vectors, points, frames, replica_side, cmd_held, elapsed, replica_wrench)
    if ints[H_STALE] == 1:
        for i in range(6):
            vectors[V_TWIST, i] = 0.0
            vectors[V_FEEDFORWARD, i] = 0.0


@kernel
def write_reference(ints: np.ndarray, vectors: np.ndarray, points: np.ndarray, frames: np.ndarray, reference: np.ndarray) -> None:
    """While the master drives its arm: its set-point, twist and feed-forward wrench into
    the arm's row of the controllers' packed reference (:class:`controllers.state.TaskReference`)."""
    if ints[H_DRIVES] == 0:
        return
    row = reference[ints[H_ARM]]
    for i in range(3):
        row[REF_POSITION + i] = points[P_HELD, i]
        for j in range(3):
            row[REF_ROTATION + 3 * i + j] = frames[R_HELD, i, j]
    for i in range(6):
        row[REF_TWIST + i] = vectors[V_TWIST, i]
        row[REF_WRENCH + i] = vectors[V_FEEDFORWARD, i]


@kernel
def port_powers(
    hand_wrench: np.ndarray, she_wrench: np.ndarray, feedback_wrench: np.ndarray, velocity: np.ndarray, out: np.ndarray
) -> None:
    """This tick's power (W) of the hand, FIC_SHE and the channel at the master's port (it
    renders the fed-back wrench ``K_A F_FB`` on the handle), each ``-(its wrench on the
    handle) . v_master``, into ``out`` (3)."""
    hand, she, channel = 0.0, 0.0, 0.0
    for i in range(6):
        hand -= hand_wrench[i] * velocity[i]
        she -= she_wrench[i] * velocity[i]
        channel -= feedback_wrench[i] * velocity[i]
    out[0], out[1], out[2] = hand, she, channel


@kernel
def coupling_tick(
    ints: np.ndarray, floats: np.ndarray, vectors: np.ndarray, points: np.ndarray, frames: np.ndarray,
    feedback: np.ndarray, command: np.ndarray, master_side: np.ndarray, replica_side: np.ndarray,
    fb_ints: np.ndarray, fb_floats: np.ndarray, fb_draws: np.ndarray, fb_slots: np.ndarray, fb_payloads: np.ndarray,
    fb_held: np.ndarray, cmd_ints: np.ndarray, cmd_floats: np.ndarray, cmd_draws: np.ndarray, cmd_slots: np.ndarray,
    cmd_payloads: np.ndarray, cmd_held: np.ndarray, device_state: np.ndarray, hand_target: np.ndarray,
    device_params: np.ndarray, device_scalars: np.ndarray, she_axis: np.ndarray, she_continuous: bool, she_passive: bool,
    she_state: np.ndarray, device_wrenches: np.ndarray, replica_wrenches: np.ndarray, reference: np.ndarray,
    powers: np.ndarray,
) -> None:  # fmt: skip
    """One tick of the simulated master's coupling: feedback channel, master, command
    channel, replica set-point (see the module docstring), then the set-point into
    ``reference`` and the master's port powers into ``powers``. ``replica_wrenches``
    (n_arms, 6) are the arms' F/T readings; the master's arm's is fed back.

    Where the env had to run this tick's work from Python first (a tool command arriving:
    its effect on the task is Python's), ``H_RAN_EARLY`` is set and the call only writes
    the reference, which the paths evaluated after that may have overwritten."""
    if ints[H_RAN_EARLY] == 1:
        ints[H_RAN_EARLY] = 0
    else:
        tick = ints[H_TICK]
        replica_wrench = replica_wrenches[ints[H_ARM]]
        feedback_half(ints, feedback, replica_side, replica_wrench, fb_ints, fb_floats, fb_draws, fb_slots, fb_payloads, fb_held)
        simulated_master(
            ints, floats, vectors, master_side, fb_held, command, device_state, hand_target, device_params, device_scalars,
            she_axis, she_continuous, she_passive, she_state, device_wrenches,
        )  # fmt: skip
        channel_send_if_due(cmd_ints, cmd_floats, cmd_draws, cmd_slots, cmd_payloads, tick, command)
        replica_half(ints, floats, vectors, points, frames, replica_side, replica_wrench, cmd_ints, cmd_slots, cmd_payloads, cmd_held)
        port_powers(device_wrenches[W_HAND], device_wrenches[W_SHE], device_wrenches[W_FEEDBACK], device_state[ROW_VELOCITY, :6], powers)
        ints[H_TICK] = tick + 1
    write_reference(ints, vectors, points, frames, reference)
