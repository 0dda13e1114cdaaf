"""Base environment: two Pandas under FIC or IC, one operator action per step.

The env owns the inner loop (Gymnasium's ``MujocoEnv.do_simulation`` would hold ``ctrl``
constant): each ``step()`` hands one operator action to the operator link
(:mod:`telecoop_envs.operator_link`: via-points or a haptic master, across the channel),
then runs ``frame_skip`` physics ticks of 1 ms, each ``mj_step1`` -> what the channel
delivers and the references -> both arms' controllers -> tick models (materials) ->
energy monitor -> ``mj_step2``.

Tasks subclass :class:`TeleCoopEnv` and override the ``_task_*`` hooks: scene props,
workspace, tick models, episode reset, task state, extra observation fields, reward,
termination and info.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import mujoco
import numpy as np

from controllers.impedance import CONTROLLERS, make_controller
from controllers.params import PANDA_HOME, ControllerParams
from controllers.robot_description import tool_spec
from controllers.so3 import orientation_error
from controllers.state import ARM_DOF
from controllers.trajectory import TrajectoryLimits, ViaPointTrajectory
from telecoop_envs.channel import ChannelConfig
from telecoop_envs.energy import EnergyMonitor
from telecoop_envs.ft_sensor import FlangeWrenchSensors
from telecoop_envs.haptic_teleop import HapticConfig
from telecoop_envs.mujoco_state import MujocoRobotState
from telecoop_envs.observations import ObservationField, ObservationLayout
from telecoop_envs.operator_link import OperatorLink
from telecoop_envs.scene import ARM_NAMES, FINGER_TRAVEL, TABLE_TOP_HEIGHT, ArmHandles, SceneConfig, build_scene
from telecoop_envs.via_point_actions import ViaPointActionConfig, WorkspaceBounds

# A joint faster than this multiple of its rated limit means the simulation diverged.
DIVERGENCE_VELOCITY_FACTOR = 4.0
_INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


class TickModel(Protocol):
    """A force model that runs inside the 1 kHz loop (a material, a co-worker's hand).

    ``begin_step`` is called once per env step, with the env's generator for every random
    draw; ``apply`` once per tick, after MuJoCo's position and velocity stages, and adds
    its wrenches to ``data.xfrc_applied`` (which the env clears every tick).
    """

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None: ...

    def apply(self) -> None: ...


@dataclass(frozen=True)
class EnvState:
    """Everything needed to put the env back where it was: joint state and task state."""

    qpos: np.ndarray
    qvel: np.ndarray
    task: Any


def default_workspace(base_position: np.ndarray) -> WorkspaceBounds:
    """Set-point box in front of an arm: 0.30-0.65 m ahead, +-0.30 m aside, 5-55 cm above
    the table.

    Kept inside the Panda's dexterous region with the hand pointing down: the far corner
    leaves the wrist ~7 cm short of full stretch (0.7 m from the shoulder) and the near
    low corner keeps joint 4 off its -3.07 rad limit. Targets beyond it are reachable only
    through a singular or folded-to-the-limit arm.
    """
    x, y, _ = base_position
    return WorkspaceBounds(
        low=(x + 0.30, y - 0.30, TABLE_TOP_HEIGHT + 0.05), high=(x + 0.65, y + 0.30, TABLE_TOP_HEIGHT + 0.55)
    )


def _copy_observation(observation: np.ndarray | dict[str, np.ndarray]) -> np.ndarray | dict[str, np.ndarray]:
    if isinstance(observation, dict):
        return {k: v.copy() for k, v in observation.items()}
    return observation.copy()


class TeleCoopEnv(gym.Env):
    """Dual-arm tele-cooperation environment (see the README for every kwarg).

    Args:
        controller: "fic" (Fractal Impedance Control) or "ic" (classic impedance control).
        controller_params: gains shared by both arms; defaults are the authors' Panda values.
        action_mode: "via_point" (Cartesian set-points for both arms) or "haptic" (a
            simulated haptic master drives ``haptic_arm``; the other arm takes via-points).
        target_mode: "absolute" or "delta" via-points.
        obs_mode: "flat" (Box) or "dict".
        frame_skip: 1 ms physics ticks per step (100: a 10 Hz operator).
        trajectory_limits: speed limits of the cubic via-point paths.
        reset_noise_scale: half-width of the uniform joint noise added to the home posture at
            reset, rad (drawn from ``np_random``).
        render_mode: None or "rgb_array".
        delay, jitter, bandwidth, loss: the teleoperation channel between operator and
            replica, both directions (:class:`telecoop_envs.channel.ChannelConfig`): one-way
            delay (s), extra uniform delay per packet (s), packet rate (Hz), loss probability.
        haptic_arm: the arm the haptic master drives ("left" or "right").
        haptic_config: master device, hand, master controller and mapping (haptic mode).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        controller: str = "fic",
        controller_params: ControllerParams | None = None,
        action_mode: str = "via_point",
        target_mode: str = "absolute",
        obs_mode: str = "flat",
        frame_skip: int = 100,
        trajectory_limits: TrajectoryLimits | None = None,
        reset_noise_scale: float = 0.02,
        render_mode: str | None = None,
        render_width: int = 640,
        render_height: int = 480,
        delay: float = 0.0,
        jitter: float = 0.0,
        bandwidth: float = 1000.0,
        loss: float = 0.0,
        haptic_arm: str = "left",
        haptic_config: HapticConfig | None = None,
    ) -> None:
        if controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {controller!r}; choose one of {sorted(CONTROLLERS)}")
        if not (isinstance(frame_skip, int | np.integer) and frame_skip >= 1):
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        if not (np.isfinite(reset_noise_scale) and reset_noise_scale >= 0.0):
            raise ValueError(f"reset_noise_scale must be finite and >= 0, got {reset_noise_scale}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r}; choose one of {self.metadata['render_modes']}")
        self.controller_name = controller
        self.action_mode = action_mode
        self.frame_skip = int(frame_skip)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_mode = render_mode
        self._render_size = (render_height, render_width)
        self._renderer: mujoco.Renderer | None = None

        self.scene = build_scene(self._task_scene_config())
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.arms = self.scene.arms
        self.n_arms = len(self.arms)
        self.dt = self.model.opt.timestep * self.frame_skip
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

        self.controller = make_controller(controller, controller_params, n_arms=self.n_arms, dt=self.model.opt.timestep)
        self.trajectory = ViaPointTrajectory(self.n_arms, trajectory_limits)
        self.robot = MujocoRobotState(self.model, self.data, self.arms)  # the controllers' view of data
        self._ctrl_index = np.stack([a.actuator_index for a in self.arms])
        self._home_qpos = self._home_configuration()
        self.nominal_rotations = self._nominal_tool_rotations()
        self.workspaces = tuple(self._task_workspace(arm) for arm in self.arms)
        replica_fields = self._robot_observation_fields() + self._task_observation_fields()
        self._replica_layout = ObservationLayout(replica_fields, "flat")
        self.link = OperatorLink(
            action_mode,
            ChannelConfig(delay=delay, jitter=jitter, bandwidth=bandwidth, loss=loss),
            ViaPointActionConfig(target_mode=target_mode),
            self.workspaces,
            self.nominal_rotations,
            self.trajectory,
            self._set_tool_command,
            ARM_NAMES,
            haptic_arm,
            haptic_config,
            self._replica_layout.size,
            self.model.opt.timestep,
        )
        self.action_map = self.link.action_map
        self.action_space = self.link.action_space
        self.observation_layout = ObservationLayout(replica_fields + self.link.observation_fields(), obs_mode)
        self.observation_space = self.observation_layout.space()
        self.flange_sensors = FlangeWrenchSensors(self.model, self.data, self.arms)
        self.energy = EnergyMonitor(self._energy_ports(), self.model.opt.timestep)
        self._port_power = np.zeros(len(self.energy.ports))
        port_sites = np.array([[a.tcp_site, a.ft_site] for a in self.arms], dtype=np.int64)
        self._energy_arguments = (
            self.robot.state.jacobian,
            self.data.qvel,
            self.robot.state.dof_index,
            self.data.site_xpos,
            port_sites,
            self.controller.wrench,
        )
        self._tick = 0
        self._step_count = 0
        self.tool_command = np.zeros(self.n_arms)
        self._failed = False
        self._warnings_before = [0] * len(_INSTABILITY_WARNINGS)
        self._last_observation: np.ndarray | dict[str, np.ndarray] | None = None
        self._step_wrench = np.zeros((self.n_arms, 6))
        self.tick_models: tuple[TickModel, ...] = tuple(self._task_tick_models())

    # ------------------------------------------------------------------ task hooks
    def _task_scene_config(self) -> SceneConfig:
        return SceneConfig()

    def _task_workspace(self, arm: ArmHandles) -> WorkspaceBounds:
        return default_workspace(arm.base_position)

    def _task_tick_models(self) -> list[TickModel]:
        """Force models run every tick (materials, co-workers); built after the scene."""
        return []

    def _task_get_state(self) -> Any:
        """A copy of the task's own state (e.g. drilled holes), for :meth:`get_state`."""
        return None

    def _task_set_state(self, state: Any) -> None:
        """Restore what :meth:`_task_get_state` returned."""

    def _task_reset(self) -> None:
        """Draw the episode's task state (from ``self.np_random``)."""

    def _task_observation_fields(self) -> list[ObservationField]:
        return []

    def _task_observation(self) -> dict[str, np.ndarray]:
        return {}

    def _task_advance(self) -> None:
        """Update the task after the physics of one step (e.g. switch targets)."""

    def _task_reward(self) -> float:
        return 0.0

    def _task_terminated(self) -> bool:
        return False

    def _task_info(self) -> dict[str, Any]:
        return {}

    def _task_initial_tool_command(self) -> np.ndarray:
        """Tool commands at reset: the hand open (+1), a spindle off (-1)."""
        return np.array([1.0 if tool_spec(arm.tool).command == "gripper" else -1.0 for arm in self.arms])

    # ------------------------------------------------------------------ setup helpers
    def _home_configuration(self) -> np.ndarray:
        qpos = self.model.qpos0.copy()
        for arm in self.arms:
            qpos[arm.qpos_index] = PANDA_HOME
        return qpos

    def _nominal_tool_rotations(self) -> np.ndarray:
        """TCP orientation of each arm at the home posture (tool pointing down)."""
        self.data.qpos[:] = self._home_qpos
        mujoco.mj_kinematics(self.model, self.data)
        return np.stack([self.data.site_xmat[a.tcp_site].reshape(3, 3).copy() for a in self.arms])

    def _robot_observation_fields(self) -> list[ObservationField]:
        fields = []
        for arm in self.arms:
            n = arm.name
            fields += [
                ObservationField(f"{n}/joint_pos", ARM_DOF, "joint angles, rad"),
                ObservationField(f"{n}/joint_vel", ARM_DOF, "joint velocities, rad/s"),
                ObservationField(f"{n}/tcp_pos", 3, "tool-centre point, world frame, m"),
                ObservationField(f"{n}/tcp_rot", 3, "TCP orientation as rotation vector from nominal, world frame, rad"),
                ObservationField(f"{n}/setpoint_pos", 3, "current via-point set-point, world frame, m"),
                ObservationField(f"{n}/setpoint_rot", 3, "set-point orientation from nominal, rad"),
                ObservationField(f"{n}/flange_wrench", 6, "wrench on the tool from the environment at the F/T sensor, world axes, N and N m"),
                ObservationField(f"{n}/tool_command", 1, "last tool command in [-1, 1]"),
            ]
        return fields

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, size=(self.n_arms, ARM_DOF))
        qpos = self._home_qpos.copy()
        for i, arm in enumerate(self.arms):
            qpos[arm.qpos_index] += noise[i]
        self.tool_command = self._task_initial_tool_command().astype(np.float64)
        self._apply_tool_commands()
        for arm in self.arms:  # start the fingers where their servo holds them
            if arm.gripper_actuator >= 0:
                finger = self.model.actuator_trnid[arm.gripper_actuator, 0]
                qpos[self.model.jnt_qposadr[finger]] = self.data.ctrl[arm.gripper_actuator]
        self._tick = 0
        self._step_count = 0
        self._set_physics_state(qpos, np.zeros(self.model.nv))
        self._task_reset()
        self._reset_link()
        self.energy.reset()
        self._failed = False
        return self._observation(), self._info()

    def get_state(self) -> EnvState:
        """A copy of the joint state and the task state (holes, targets...)."""
        return EnvState(qpos=self.data.qpos.copy(), qvel=self.data.qvel.copy(), task=self._task_get_state())

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray, task_state: Any = None) -> None:
        """Set joint positions and velocities; controllers and paths re-anchor at the new pose.

        The task state (e.g. drilled holes) is kept, or replaced by ``task_state`` from
        :meth:`get_state` when given. The channel is emptied (it carries the new state from
        now on) and a haptic master returns to rest, its replica holding the new pose.
        """
        qpos = np.asarray(qpos, dtype=np.float64)
        qvel = np.asarray(qvel, dtype=np.float64)
        if qpos.shape != (self.model.nq,) or qvel.shape != (self.model.nv,):
            raise ValueError(f"set_state needs qpos ({self.model.nq},) and qvel ({self.model.nv},), got {qpos.shape}, {qvel.shape}")
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
            raise ValueError("set_state got non-finite qpos or qvel")
        self._set_physics_state(qpos, qvel)
        if task_state is not None:
            self._task_set_state(task_state)
        self._reset_link()

    def _set_physics_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        state = self.robot.refresh()
        self.controller.reset(np.stack([self.data.qfrc_bias[a.dof_index] for a in self.arms]))
        self.trajectory.reset(
            self.data.time,
            np.stack([state.site_pos[a.tcp_site] for a in self.arms]),
            np.stack([state.site_mat[a.tcp_site].reshape(3, 3) for a in self.arms]),
        )

    def _reset_link(self) -> None:
        state = self.robot.refresh()
        tcp = [a.tcp_site for a in self.arms]
        self.link.reset(self._tick, state.site_pos[tcp].copy(), state.site_mat[tcp].reshape(-1, 3, 3).copy())
        self.link.reset_feedback(self._tick, self._replica_flat_observation())

    def step(self, action: np.ndarray):
        if self._failed:
            raise RuntimeError("the simulation diverged in an earlier step; call reset() before step()")
        action = self._validated_action(action)
        self._step_count += 1
        self.link.begin_step(action, self._step_count, self.data.time, self._tick, self.frame_skip, self.np_random)
        self._simulate(self.frame_skip)
        failure = self._divergence_reason()
        if failure is not None:
            self._failed = True
            info = {"failure": failure}
            return _copy_observation(self._last_observation), 0.0, False, True, info
        self._task_advance()
        observation = self._observation()
        return observation, float(self._task_reward()), bool(self._task_terminated()), False, self._info()

    def _validated_action(self, action: np.ndarray) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action must be a numeric array of shape {self.action_space.shape}") from exc
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action contains NaN or inf: {a}")
        return a

    def _set_tool_command(self, arm: int, command: float) -> None:
        """Apply one arm's tool command on the replica (called when a command arrives)."""
        self.tool_command[arm] = command
        self._apply_tool_commands()

    def _apply_tool_commands(self) -> None:
        for arm, command in zip(self.arms, self.tool_command, strict=True):
            if arm.gripper_actuator >= 0:
                self.data.ctrl[arm.gripper_actuator] = 0.5 * (command + 1.0) * FINGER_TRAVEL

    def _simulate(self, n_ticks: int) -> None:
        """The 1 kHz loop, ``n_ticks`` times: what the channel delivers, paths, both
        controllers, tick models, energy monitor, physics; the operator's delayed view of
        the replica is sampled at the channel's rate."""
        m, d = self.model, self.data
        robot, trajectory, controller, link = self.robot, self.trajectory, self.controller, self.link
        ctrl, ctrl_index = d.ctrl, self._ctrl_index
        tick_models, applied = self.tick_models, d.xfrc_applied
        for tick_model in tick_models:
            tick_model.begin_step(n_ticks, self.np_random)
        self._warnings_before = [d.warning[w].number for w in _INSTABILITY_WARNINGS]
        direct, feedback, haptic = link.passes_through, link.has_feedback, link.haptic is not None
        read_wrench = self.flange_sensors.read
        integrate_energy, energy_arguments, power = self.energy.integrate_with_arms, self._energy_arguments, self._port_power
        for _ in range(n_ticks):
            mujoco.mj_step1(m, d)
            tick = self._tick
            wrench = read_wrench()  # F/T sensors as the last physics step left them
            if feedback and link.feedback_due(tick):  # the replica's state now, for the operator
                link.send_feedback(tick, self._replica_flat_observation())
            reference = trajectory.evaluate(d.time) if direct else link.reference(tick, d.time, wrench)
            controller.compute(robot.refresh(), reference, ctrl, ctrl_index)
            if tick_models:
                applied[:] = 0.0
                for tick_model in tick_models:
                    tick_model.apply()
            if haptic:
                self._master_port_powers()
            integrate_energy(energy_arguments, wrench, power)
            mujoco.mj_step2(m, d)
            self._tick += 1
        mujoco.mj_forward(m, d)  # the step-end sample for the channel is taken by _observation

    def _energy_ports(self) -> list[str]:
        ports = [f"{kind}_{arm.name}" for arm in self.arms for kind in ("controller", "environment")]
        if self.link.haptic is not None:
            ports += ["hand", "master_she", "channel_master"]
        return ports

    def _master_port_powers(self) -> None:
        """This tick's power at the haptic master's ports (the arm ports come from the
        energy monitor's kernel)."""
        master, power, row = self.link.haptic.master, self._port_power, 2 * self.n_arms
        power[row] = master.hand_wrench @ master.velocity
        power[row + 1] = master.she_wrench @ master.velocity
        power[row + 2] = master.feedback_wrench @ master.velocity

    def _divergence_reason(self) -> str | None:
        d = self.data
        for w, before in zip(_INSTABILITY_WARNINGS, self._warnings_before, strict=True):
            if d.warning[w].number > before:
                return f"MuJoCo reported {w.name} (unstable simulation) before t = {d.time:.3f} s"
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return f"non-finite joint state at t = {d.time:.3f} s"
        for arm in self.arms:
            speed = np.abs(d.qvel[arm.dof_index])
            limit = DIVERGENCE_VELOCITY_FACTOR * arm.velocity_limit
            if np.any(speed > limit):
                j = int(np.argmax(speed / limit))
                return (
                    f"{arm.name} joint {j + 1} at {speed[j]:.2f} rad/s, over {DIVERGENCE_VELOCITY_FACTOR:g}x its "
                    f"{arm.velocity_limit[j]:.3f} rad/s limit, at t = {d.time:.3f} s"
                )
        return None

    # ------------------------------------------------------------------ readouts
    def tool_pose(self, arm: int) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and rotation matrix of arm ``arm``, world frame."""
        site = self.arms[arm].tcp_site
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    def flange_wrench(self, arm: int) -> np.ndarray:
        """Wrench the environment applies to the tool, at the F/T sensor, world axes (N, N m).

        The sensor reads the wrench the flange applies to the tool subtree; the tool's own
        weight is removed (as a tared real sensor would), inertial loads are not
        (:class:`telecoop_envs.ft_sensor.FlangeWrenchSensors`).
        """
        return self.flange_sensors.read()[arm].copy()

    def _robot_observation(self) -> dict[str, np.ndarray]:
        d, values = self.data, {}
        wrench = self.flange_sensors.read()
        for i, arm in enumerate(self.arms):
            position, rotation = self.tool_pose(i)
            n = arm.name
            values[f"{n}/joint_pos"] = d.qpos[arm.qpos_index]
            values[f"{n}/joint_vel"] = d.qvel[arm.dof_index]
            values[f"{n}/tcp_pos"] = position
            values[f"{n}/tcp_rot"] = orientation_error(rotation, self.nominal_rotations[i])
            setpoint_position, setpoint_rotation = self.link.setpoint(i)
            values[f"{n}/setpoint_pos"] = setpoint_position
            values[f"{n}/setpoint_rot"] = orientation_error(setpoint_rotation, self.nominal_rotations[i])
            values[f"{n}/flange_wrench"] = self._step_wrench[i] = wrench[i]
            values[f"{n}/tool_command"] = self.tool_command[i : i + 1]
        return values

    def _replica_flat_observation(self) -> np.ndarray:
        """The replica side's observation fields, flat (what crosses the feedback channel)."""
        return self._replica_layout.build({**self._robot_observation(), **self._task_observation()})

    def _observation(self):
        """The operator's observation: the replica's fields as the channel delivers them
        (also refreshing the true values that reward and info use), plus local fields."""
        truth = self._replica_flat_observation()
        if self.link.feedback_due(self._tick):  # this tick's sample, built once for both uses
            self.link.send_feedback(self._tick, truth)
        replica = self.link.operator_view(self._tick, truth)
        values = {**self._replica_layout.unpack(replica), **self.link.local_observation()}
        observation = self.observation_layout.build(values)
        self._last_observation = observation
        return observation

    def pose_errors(self, positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) from each TCP to the given world poses."""
        distance = np.empty(self.n_arms)
        angle = np.empty(self.n_arms)
        for i in range(self.n_arms):
            p, R = self.tool_pose(i)
            distance[i] = np.linalg.norm(positions[i] - p)
            angle[i] = np.linalg.norm(orientation_error(rotations[i], R))
        return distance, angle

    def tracking_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) between the TCP and its controller's desired
        pose (the via-point path, or the haptic master's mapped pose)."""
        ref = self.trajectory.evaluate(self.data.time)
        self.link.override_reference(ref)
        return self.pose_errors(ref.position, ref.rotation)

    def _info(self) -> dict[str, Any]:
        position_error, angle_error = self.tracking_errors()
        info: dict[str, Any] = {"time": float(self.data.time)}
        for i, arm in enumerate(self.arms):
            info[arm.name] = {
                "tracking_error_pos": float(position_error[i]),
                "tracking_error_rot": float(angle_error[i]),
                "flange_wrench": self._step_wrench[i].copy(),  # read once, by the observation
                "commanded_wrench": self.controller.wrench[i].copy(),
                "phase": self.controller.phase[i].copy(),
                "torque": self.controller.torque[i].copy(),
            }
        info["energy"] = self.energy.report()
        haptic = self.link.haptic
        if haptic is not None:
            info["master"] = {
                "pose": haptic.master.pose.copy(),
                "motor_wrench": haptic.master.motor_wrench.copy(),
                "hand_wrench": haptic.master.hand_wrench.copy(),
                "grasp_pressed": haptic.master.grasp_pressed,
                "replica_following": haptic.pressed,
                "received_wrench": haptic.received_wrench.copy(),
            }
        info.update(self._task_info())
        return info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            height, width = self._render_size
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera="overview")
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

