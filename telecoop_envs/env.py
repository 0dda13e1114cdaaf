"""The base env: two Pandas under FIC or IC, one operator action per step.

The env owns the inner loop (Gymnasium's ``MujocoEnv.do_simulation`` would hold ``ctrl``
constant): each ``step()`` hands one operator action to the operator link
(:mod:`telecoop_envs.teleop.operator_link`: via-points or a haptic master, across the
channel), then runs ``frame_skip`` physics ticks of 1 ms, each ``mj_step1`` -> what the
channel delivers and the references -> both arms' controllers -> tick models (materials,
co-workers) -> passivity observer -> ``mj_step2``.

A task subclasses :class:`TeleCoopEnv` and overrides hooks; none is required. Hooks that
describe the task are queries, called once while the base is constructed, and must not
create state the task relies on later:

- ``scene_config()``: the tools and props to compile into the scene;
- ``arm_workspace(arm)``: an arm's set-point box (world frame, m);
- ``task_observation_fields()``: the task's observation fields.

Hooks named for when they run:

- ``initialize_episode()``: at ``reset``, after the arms are placed and before the
  channel is primed; draws the episode's task state from ``self.np_random``;
- ``after_tool_command(arm, command)``: when a tool command reaches the replica;
- ``after_step()``: after the physics of a step, before its observation and reward.

Readouts, called after ``after_step``: ``task_observation()``, ``get_reward()`` (total and
named terms, reported in ``info``), ``should_terminate()``, ``task_info()``; and
``get_task_state()`` / ``set_task_state(state)``, ``initial_tool_command()``,
``operator_facts()``, ``privileged_observation()``. Objects that run in the loop (tick
models) are built by the task after ``super().__init__()`` and registered with
:meth:`TeleCoopEnv.add_tick_model`.

The step's contract: the step-end flange wrench (:meth:`TeleCoopEnv.step_wrench`, what the
observation, reward and info read) is measured once, right after the physics and before
``after_step`` and every readout, so they may run in any order; ``info`` has the same keys
on every step (``diverged`` and ``failure`` included; on a diverged step every float in it
but the time is NaN, its reward terms too, and ``is_success`` is False); and
``render_mode="human"`` shows each step in the viewer from ``step`` and ``reset``
(Gymnasium's convention).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, SupportsFloat, TypeVar

import gymnasium as gym
import mujoco
import numpy as np

from controllers.kernel_call import KernelCall, TickWork, clear
from controllers.params import PANDA_HOME, ControllerParams
from controllers.registry import CONTROLLERS, make_controller
from controllers.robot_description import tool_spec
from controllers.so3 import orientation_error_into
from controllers.state import ARM_DOF
from controllers.trajectory import TrajectoryLimits, ViaPointTrajectory
from telecoop_envs.core.divergence import DivergenceDetector
from telecoop_envs.core.ft_sensors import FlangeWrenchSensors
from telecoop_envs.core.observations import Observation, ObservationField, ObservationLayout
from telecoop_envs.core.passivity_observer import ArmPortInputs, PassivityObserver
from telecoop_envs.core.rendering import RENDER_MODES, ArmOverlay, CoworkerVisual, SceneRenderer
from telecoop_envs.core.robot_state import MujocoRobotState
from telecoop_envs.core.scene import ARM_NAMES, FINGER_TRAVEL, TABLE_TOP_HEIGHT, ArmHandles, SceneConfig, build_scene
from telecoop_envs.core.tick_model import TickModel
from telecoop_envs.physics.joint_friction import JointFriction, JointFrictionParams
from telecoop_envs.teleop.channel import ChannelConfig
from telecoop_envs.teleop.haptic_coupling import HapticConfig
from telecoop_envs.teleop.master_handle import HandleDriven, MasterHandle, add_master_handle
from telecoop_envs.teleop.operator_link import OperatorLink
from telecoop_envs.teleop.operator_view import OperatorView
from telecoop_envs.teleop.via_point_actions import ViaPointActionConfig, WorkspaceBounds

TICK_LOOPS = ("compiled", "python")
REWARD_TYPES = ("dense", "sparse", "v0")


class RobotFieldSlices(NamedTuple):
    """Where one arm's fields lie in the flat replica observation."""

    joint_pos: slice
    joint_vel: slice
    tcp_pos: slice
    tcp_rot: slice
    setpoint_pos: slice
    setpoint_rot: slice
    flange_wrench: slice
    tool_command: slice


@dataclass(frozen=True)
class EnvState:
    """Everything needed to put the env back where it was: joint state and task state."""

    qpos: np.ndarray
    qvel: np.ndarray
    task: Any


MAX_TICK_WORKS = 64  # compiled loops kept per env (one per set of tick-model and link arguments)


def default_workspace(base_position: np.ndarray) -> WorkspaceBounds:
    """Set-point box in front of an arm: 0.30-0.65 m ahead, +-0.30 m aside, 5-55 cm above
    the table.

    Kept inside the Panda's dexterous region with the hand pointing down: the far corner
    leaves the wrist ~7 cm short of full stretch (0.7 m from the shoulder) and the near
    low corner keeps joint 4 off its -3.07 rad limit. Targets beyond it are reachable only
    through a singular or folded-to-the-limit arm.
    """
    x, y, _ = base_position
    return WorkspaceBounds(low=(x + 0.30, y - 0.30, TABLE_TOP_HEIGHT + 0.05), high=(x + 0.65, y + 0.30, TABLE_TOP_HEIGHT + 0.55))


EnvT = TypeVar("EnvT", bound="TeleCoopEnv")


def unwrap(env: gym.Env, kind: type[EnvT]) -> EnvT:
    """The TeleCoop env under ``env``'s wrappers, checked to be a ``kind`` (a typed
    ``env.unwrapped``)."""
    task = env.unwrapped
    if not isinstance(task, kind):
        raise TypeError(f"expected a {kind.__name__} under the wrappers, got {type(task).__name__}")
    return task


def _copy_observation(observation: Observation) -> Observation:
    if isinstance(observation, dict):
        return {k: v.copy() for k, v in observation.items()}
    return observation.copy()


class TeleCoopEnv(gym.Env[Observation, np.ndarray]):
    """Dual-arm tele-cooperation environment: two Pandas under FIC or IC, one operator action per step.

    Args:
        controller: "fic" (Fractal Impedance Control), "ic" (classic impedance control with
            the authors' gains), "ic_critical" (the same stiffness, with the damping
            matrix that damps every mode of each arm's task-space dynamics at the posture
            critically), "osc" (operational-space control with the IC's stiffness outside
            ``Lambda``, so the IC's static compliance on every axis, and an inertia-shaped
            damping critical in every mode), "osc_robosuite" (robosuite's ``OSC_POSE``
            defaults: k_p = 150 1/s^2 inside ``Lambda``; both
            :mod:`controllers.operational_space`) or "vic_tank" (the IC's stiffness plus
            the FIC's extra stiffness, paid for by an energy tank per arm whose level is
            ``info[<arm>]["tank_energy"]``; :mod:`controllers.energy_tank`).
        controller_params: gains shared by both arms (and the VIC's tank); defaults are the
            authors' Panda values (``TaskSpaceGains(damping_on="velocity_error")`` damps
            the velocity error to the path instead of the velocity).
        action_mode: "via_point" (Cartesian set-points for both arms),
            "via_point_impedance" (the same, plus a stiffness and a damping ratio per axis
            and arm within ``controller_params.impedance``, as in VICES;
            :mod:`telecoop_envs.teleop.impedance_actions`), "haptic" (a
            simulated haptic master drives ``haptic_arm``; the other arm takes via-points)
            or "shared" (the master's and both arms' via-point commands, and a selector
            that switches ``haptic_arm`` between them inside an episode;
            :mod:`telecoop_envs.teleop.operator_link`).
        target_mode: "absolute" (set-points in each arm's workspace box) or "delta" (moves
            of the current set-point, 5 cm and 0.15 rad per unit of action).
        obs_mode: "flat" (Box) or "dict".
        frame_skip: 1 ms physics ticks per step (100: a 10 Hz operator).
        trajectory_limits: speed, acceleration and jerk limits of the cubic via-point paths
            (default 0.25 m/s, 2.5 m/s^2, 10 m/s^3; 1 rad/s, 10 rad/s^2, 100 rad/s^3).
        reset_noise_scale: half-width of the uniform joint noise added to the home posture at
            reset, rad (drawn from ``np_random``).
        render_mode: None, "rgb_array" (RGB images), "depth_array" (depth from the camera,
            m) or "human" (MuJoCo's passive viewer; needs a display)
            (:mod:`telecoop_envs.core.rendering`).
        render_width, render_height: image size, pixels.
        render_camera: a named camera of the scene ("overview", "left/tool", "right/tool",
            and the task's own); None: the task's ``default_camera``, which frames its work.
        render_overlays: draw the path's reference and goal and the measured (red) and
            commanded (blue) forces into the images.
        delay, jitter, bandwidth, loss: the teleoperation channel between operator and
            replica, both directions (:class:`telecoop_envs.teleop.channel.ChannelConfig`):
            one-way delay (s, up to 5), extra uniform delay per packet (s; packets may
            reorder, the newest wins), packet rate (Hz, sample-and-hold), loss probability
            (the receiver holds the last value).
        passivity: "none", "tdpa" (time-domain passivity controllers at the haptic
            channel's ports) or "tdpa_er" (the same with energy reflection); haptic and
            shared modes; the observers always run,
            ``info["master"]["channel_ports"]``;
            :mod:`telecoop_envs.teleop.time_domain_passivity`).
        haptic_arm: the arm the haptic master drives ("left" or "right").
        haptic_config: master device, hand, master controller and mapping (haptic mode);
            its ``person`` (a real device) or ``remote`` (a master process across a link)
            takes the simulated hand's and master's place.
        joint_friction: the Panda's identified joint friction (Gaz et al. 2019) on every arm
            joint: False (frictionless joints), True (the published values) or a
            :class:`telecoop_envs.physics.JointFrictionParams`.
        tick_loop: "compiled" (each step's ticks, the simulated haptic master's included, as
            one compiled call into MuJoCo's C step functions that releases the GIL, stopping
            only at a delayed channel's few ticks with Python work) or "python" (the
            reference loop, which returns to Python every tick; a person's device or a
            remote master, read in Python every tick, always run in it). Both give
            bit-equal rollouts.
        reward_type: "dense" (the task's staged reward: each stage's progress and the
            success events, every term in ``info``), "sparse" (only the success events,
            ``info["reward_success"]``) or "v0" (the first version's reward, which the
            ``-v0`` ids keep so that results made with them stay reproducible).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}
    default_camera = "overview"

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
        render_camera: str | None = None,
        render_overlays: bool = False,
        delay: float = 0.0,
        jitter: float = 0.0,
        bandwidth: float = 1000.0,
        loss: float = 0.0,
        passivity: str = "none",
        haptic_arm: str = "left",
        haptic_config: HapticConfig | None = None,
        joint_friction: bool | JointFrictionParams = True,
        tick_loop: str = "compiled",
        reward_type: str = "dense",
    ) -> None:
        self._check_options(controller=controller, frame_skip=frame_skip, reset_noise_scale=reset_noise_scale, render_mode=render_mode)
        if tick_loop not in TICK_LOOPS:
            raise ValueError(f"unknown tick_loop {tick_loop!r}; choose one of {TICK_LOOPS}")
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"unknown reward_type {reward_type!r}; choose one of {REWARD_TYPES}")
        self.reward_type = reward_type
        self._potentials: dict[str, float] = {}  # the stage potentials after the last step
        self._progress: dict[str, float] = {}  # their change over the last step
        self.tick_loop = tick_loop
        self.controller_name = controller
        self.action_mode = action_mode
        self.frame_skip = int(frame_skip)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_mode = render_mode
        person = None if haptic_config is None else haptic_config.person
        self._build_physics(master_handle=isinstance(person, HandleDriven))
        self._build_control(controller, controller_params, trajectory_limits)
        if action_mode == "via_point_impedance":
            self.controller.params.check_impedance_range()
        self._build_operator_link(
            action_mode=action_mode,
            channel=ChannelConfig(delay=delay, jitter=jitter, bandwidth=bandwidth, loss=loss, passivity=passivity),
            action_config=ViaPointActionConfig(target_mode=target_mode),
            haptic_arm=haptic_arm,
            haptic_config=haptic_config,
        )
        self._attach_master_handle(person, haptic_config)
        self._build_spaces(obs_mode)
        self._build_monitors()
        self.tick_models: list[TickModel] = []
        self._clock = np.zeros(1)  # the simulation time of the tick, s, for the fused path evaluation
        self._tick_works: dict[tuple[Any, ...], TickWork] = {}
        self._model_address, self._data_address = self.model._address, self.data._address
        self._add_joint_friction(joint_friction)
        self._tick = 0
        self._step_count = 0
        self._failed = False
        self._last_observation: Observation | None = None
        self._step_wrench = np.zeros((self.n_arms, 6))
        self._renderer = (
            None
            if render_mode is None
            else SceneRenderer(
                self.model,
                self.data,
                mode=render_mode,
                camera=self.default_camera if render_camera is None else render_camera,
                width=render_width,
                height=render_height,
                overlays=self._overlays if render_overlays else None,
                coworkers=lambda: self.coworker_visuals(),
                key_callback=self._on_viewer_key,
                text=lambda: self.viewer_text,
            )
        )
        # what a key press in the viewer does (GLFW key code -> None), e.g. a keyboard
        # device's on_key; set before the first render
        self.viewer_key_callback: Callable[[int], None] | None = None
        # text drawn in the viewer's top-left corner (human mode), its two columns, e.g. a
        # session's keys and what they do
        self.viewer_text: tuple[str, str] | None = None

    # ------------------------------------------------------------------ builders
    def _check_options(self, *, controller: str, frame_skip: int, reset_noise_scale: float, render_mode: str | None) -> None:
        if controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {controller!r}; choose one of {sorted(CONTROLLERS)}")
        if not (isinstance(frame_skip, int | np.integer) and frame_skip >= 1):
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        if not (np.isfinite(reset_noise_scale) and reset_noise_scale >= 0.0):
            raise ValueError(f"reset_noise_scale must be finite and >= 0, got {reset_noise_scale}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r}; choose one of {self.metadata['render_modes']}")

    def _build_physics(self, master_handle: bool) -> None:
        """Compile the scene with the task's props (and the mouse's master handle); the home
        posture and tool frames."""
        config = self.scene_config()
        props = (*config.props, add_master_handle) if master_handle else config.props
        self.scene = build_scene(dataclasses.replace(config, visual_meshes=self.render_mode is not None, props=props))
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.arms = self.scene.arms
        self.n_arms = len(self.arms)
        self.dt = self.model.opt.timestep * self.frame_skip
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        self._home_qpos = self._home_configuration()
        self.nominal_rotations = self._nominal_tool_rotations()
        self.workspaces = tuple(self.arm_workspace(arm) for arm in self.arms)

    def _build_control(self, controller: str, params: ControllerParams | None, limits: TrajectoryLimits | None) -> None:
        """Both arms' controllers, their via-point paths, and the controllers' view of data."""
        tools = [arm.tool for arm in self.arms]
        self.controller = make_controller(controller, params, n_arms=self.n_arms, dt=self.model.opt.timestep, tools=tools)
        self.trajectory = ViaPointTrajectory(self.n_arms, limits)
        self.robot = MujocoRobotState(self.model, self.data, self.arms)
        self._ctrl_index = np.stack([a.actuator_index for a in self.arms])
        self.tool_command = np.zeros(self.n_arms)

    def _build_operator_link(
        self,
        *,
        action_mode: str,
        channel: ChannelConfig,
        action_config: ViaPointActionConfig,
        haptic_arm: str,
        haptic_config: HapticConfig | None,
    ) -> None:
        """The operator's side: action space, channel, haptic master (haptic mode)."""
        replica_fields = self._robot_observation_fields() + self.task_observation_fields()
        self._replica_layout = ObservationLayout(replica_fields, "flat")
        self._robot_slices = [
            RobotFieldSlices(**{field: self._replica_layout.slices[f"{arm.name}/{field}"] for field in RobotFieldSlices._fields})
            for arm in self.arms
        ]
        self.link = OperatorLink(
            action_mode=action_mode,
            channel=channel,
            action_config=action_config,
            workspaces=self.workspaces,
            nominal_rotations=self.nominal_rotations,
            trajectory=self.trajectory,
            set_tool=self._set_tool_command,
            set_impedance=self.controller.set_impedance,
            impedance_range=self.controller.params.impedance,
            arm_names=ARM_NAMES,
            haptic_arm=haptic_arm,
            haptic_config=haptic_config,
            observation_size=self._replica_layout.size,
            dt=self.model.opt.timestep,
        )
        self.action_map = self.link.action_map

    def _attach_master_handle(self, person: Any, haptic_config: HapticConfig | None) -> None:
        """Give a handle-driven person's device the scene's handle, placed at each reset."""
        self._master_handle: MasterHandle | None = None
        if isinstance(person, HandleDriven) and self.link.master_arm is not None:
            assert haptic_config is not None
            self._master_handle = MasterHandle(self.model, self.data, haptic_config.mapping.position_scale)
            person.attach_handle(self._master_handle)

    def _build_spaces(self, obs_mode: str) -> None:
        self.action_space = self.link.action_space
        fields = list(self._replica_layout.fields) + self.link.observation_fields()
        self.observation_layout = ObservationLayout(fields, obs_mode)
        self.observation_space = self.observation_layout.space()

    def _build_monitors(self) -> None:
        """F/T sensors, the passivity observer on every port, the divergence detector."""
        self.flange_sensors = FlangeWrenchSensors(self.model, self.data, self.arms)
        arm_inputs = ArmPortInputs(
            jacobian=self.robot.state.jacobian,
            qvel=self.data.qvel,
            bias=self.data.qfrc_bias,
            dof_index=self.robot.state.dof_index,
            site_xpos=self.data.site_xpos,
            sites=np.array([[a.tcp_site, a.ft_site] for a in self.arms], dtype=np.int64),
            torque=self.controller.torque,
            reference_effort=self.controller.reference_effort,
            reference=self.trajectory.reference.packed,
        )
        self.passivity = PassivityObserver([a.name for a in self.arms], arm_inputs, self.link.energy_ports(), self.model.opt.timestep)
        self.divergence = DivergenceDetector(self.data, self.arms)

    def _add_joint_friction(self, joint_friction: bool | JointFrictionParams) -> None:
        if isinstance(joint_friction, JointFrictionParams):
            params = joint_friction
        elif isinstance(joint_friction, bool | np.bool_):
            if not joint_friction:
                return
            params = JointFrictionParams()
        else:
            raise ValueError(f"joint_friction must be a bool or a JointFrictionParams, got {joint_friction!r}")
        self.add_tick_model(JointFriction(self.data, [a.dof_index for a in self.arms], params))

    def add_tick_model(self, model: TickModel) -> None:
        """Run ``model`` in the 1 kHz loop from now on (after the ones added before it)."""
        self.tick_models.append(model)

    # ------------------------------------------------------------------ task hooks
    def scene_config(self) -> SceneConfig:
        """The tools and props of the task's scene (queried once, before compiling)."""
        return SceneConfig()

    def arm_workspace(self, arm: ArmHandles) -> WorkspaceBounds:
        """The set-point box of ``arm``, world frame, m (queried once per arm)."""
        return default_workspace(arm.base_position)

    def nominal_tool_rotation(self, arm: ArmHandles, home: np.ndarray) -> np.ndarray:
        """The nominal TCP orientation of ``arm`` (world frame), from its orientation at
        the home posture ``home``: via-point rotations are offsets from it, within the
        action's tilt range (queried once per arm). Default: ``home`` (tool down)."""
        return home

    def task_observation_fields(self) -> list[ObservationField]:
        """The task's fields in the replica-side observation (queried once)."""
        return []

    def initialize_episode(self) -> None:
        """At reset: draw the episode's task state (from ``self.np_random``)."""

    def after_tool_command(self, arm: int, command: float) -> None:
        """A tool command in [-1, 1] has reached arm ``arm`` of the replica."""

    def after_step(self) -> None:
        """After the physics of one step: update the task (e.g. switch targets)."""

    def task_observation(self) -> dict[str, np.ndarray]:
        """The values of :meth:`task_observation_fields` now."""
        return {}

    def get_reward(self) -> tuple[float, dict[str, float]]:
        """The step's reward and its terms (``reward_<name>``, summing to it)."""
        return 0.0, {}

    def stage_potentials(self) -> dict[str, float]:
        """Hook: the task's stage potentials now, by name (each a function of the state
        only; see :meth:`progress`). Read once after every reset and step."""
        return {}

    def progress(self, stage: str) -> float:
        """How much stage potential ``stage`` (:meth:`stage_potentials`) rose over the last
        step. A reward made of such differences is potential-based shaping (Ng, Harada and
        Russell, ICML 1999): its sum over an episode is the last potential less the first,
        so it steers a learner up the stages without changing which policies are optimal,
        and it pays nothing for holding still or for hovering at a stage."""
        return self._progress.get(stage, 0.0)

    def staged_reward(self, terms: dict[str, float], success: float) -> tuple[float, dict[str, float]]:
        """The reward of ``reward_type`` from the dense stage ``terms`` (``reward_<name>``)
        and this step's success reward ``success``: their sum (dense), or ``success``
        alone (sparse); the terms in ``info`` sum to it either way."""
        if self.reward_type == "sparse":
            return success, {"reward_success": success}
        terms = {**terms, "reward_success": success}
        return sum(terms.values()), terms

    def _restart_progress(self) -> None:
        """The stage potentials of the state just set (a reset, ``set_state``): the next
        step's progress counts from here."""
        self._potentials = {}
        self._update_progress()

    def _update_progress(self) -> None:
        """The stage potentials now, and their change since the last reset or step."""
        potentials = self.stage_potentials()
        self._progress = {k: v - self._potentials.get(k, v) for k, v in potentials.items()}
        self._potentials = potentials

    def should_terminate(self) -> bool:
        """Whether the task is over (success or failure)."""
        return False

    def task_info(self) -> dict[str, Any]:
        """The task's entries of ``info``."""
        return {}

    def get_task_state(self) -> Any:
        """A copy of the task's own state (e.g. drilled holes), for :meth:`get_state`."""
        return None

    def set_task_state(self, state: Any) -> None:
        """Restore what :meth:`get_task_state` returned."""

    def initial_tool_command(self) -> np.ndarray:
        """Tool commands at reset: the hand open (+1), a spindle off (-1)."""
        return np.array([1.0 if tool_spec(arm.tool).command == "gripper" else -1.0 for arm in self.arms])

    def operator_facts(self) -> Any:
        """The task's fixed facts an operator may know (a frozen dataclass), or None."""
        return None

    def privileged_observation(self) -> np.ndarray:
        """What a training critic may read besides the observation (an asymmetric
        actor-critic, Pinto et al., RSS 2018): task state no operator observes, e.g. the
        task's next random draws, and the terms the return to come is made of. Never part
        of the observation, never seen by an operator. Default: none."""
        return np.zeros(0)

    # ------------------------------------------------------------------ setup helpers
    def _home_configuration(self) -> np.ndarray:
        qpos = self.model.qpos0.copy()
        for arm in self.arms:
            qpos[arm.qpos_index] = PANDA_HOME
        return qpos

    def _nominal_tool_rotations(self) -> np.ndarray:
        """Each arm's nominal TCP orientation: the task's turn of the home posture's (tool
        pointing down)."""
        self.data.qpos[:] = self._home_qpos
        mujoco.mj_kinematics(self.model, self.data)
        home = [self.data.site_xmat[a.tcp_site].reshape(3, 3).copy() for a in self.arms]
        return np.stack([self.nominal_tool_rotation(arm, rotation) for arm, rotation in zip(self.arms, home, strict=True)])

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
                ObservationField(
                    f"{n}/flange_wrench", 6, "wrench on the tool from the environment at the F/T sensor, world axes, N and N m"
                ),
                ObservationField(f"{n}/tool_command", 1, "last tool command in [-1, 1]"),
            ]
        return fields

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, size=(self.n_arms, ARM_DOF))
        qpos = self._home_qpos.copy()
        for i, arm in enumerate(self.arms):
            qpos[arm.qpos_index] += noise[i]
        self.tool_command[:] = self.initial_tool_command()
        for i, arm in enumerate(self.arms):
            self._apply_tool_command(i)
            if arm.gripper_actuator >= 0:  # start the fingers where their servo holds them
                finger = self.model.actuator_trnid[arm.gripper_actuator, 0]
                qpos[self.model.jnt_qposadr[finger]] = self.data.ctrl[arm.gripper_actuator]
        self._tick = 0
        self._step_count = 0
        self._set_physics_state(qpos, np.zeros(self.model.nv))
        self.initialize_episode()
        self._reset_link()
        self.passivity.reset()
        self._failed = False
        self._measure_step_wrench()
        observation = self._observation()
        self._restart_progress()
        info = self._info()
        self._render_for_human()
        return observation, info

    def get_state(self) -> EnvState:
        """A copy of the joint state and the task state (holes, targets...)."""
        return EnvState(qpos=self.data.qpos.copy(), qvel=self.data.qvel.copy(), task=self.get_task_state())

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
            self.set_task_state(task_state)
        self._reset_link()
        self._restart_progress()

    def operator_view(self) -> OperatorView:
        """What an operator may know about this env besides its observations."""
        return self.link.operator_view(self.observation_layout, self.nominal_rotations, self.dt, self.operator_facts())

    def _set_physics_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self.flange_sensors.refresh()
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
        master_arm = self.link.master_arm
        if self._master_handle is not None and master_arm is not None:
            site = tcp[master_arm]
            self._master_handle.place(state.site_pos[site], state.site_mat[site].reshape(3, 3))
        self.link.reset_feedback(self._tick, self._replica_flat_observation())

    def step(self, action: np.ndarray) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._failed:
            raise RuntimeError("the simulation diverged in an earlier step; call reset() before step()")
        action = self._validated_action(action)
        self._step_count += 1
        self.link.begin_step(action, self._step_count, self.data.time, self._tick, self.frame_skip, self.np_random)
        self._simulate(self.frame_skip)
        failure = self.divergence.reason()
        if failure is not None:
            return self._diverged_step(failure)
        self._measure_step_wrench()
        self.after_step()
        observation = self._observation()
        self._update_progress()
        reward, reward_terms = self.get_reward()
        terminated = bool(self.should_terminate())
        info = self._info()
        info.update(reward_terms)
        self._render_for_human()
        return observation, float(reward), terminated, False, info

    def _diverged_step(self, failure: str) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """A diverged step: truncated, no reward, the last sound observation, and an info
        with every key of a sound step whose floats are NaN (what the diverged state would
        give is not data) but its ``time``, ``is_success`` False, ``diverged`` True and
        ``failure`` why."""
        self._failed = True
        assert self._last_observation is not None  # reset() built one
        with np.errstate(all="ignore"):
            self._measure_step_wrench()
            _, reward_terms = self.get_reward()
            info = _without_data({**self._info(), **reward_terms})
        info.update(time=float(self.data.time), diverged=True, failure=failure)
        if "is_success" in info:
            info["is_success"] = False
        return _copy_observation(self._last_observation), 0.0, False, True, info

    def _measure_step_wrench(self) -> None:
        """Read the flange F/T sensors once for the step's readouts (:meth:`step_wrench`)."""
        self._step_wrench[:] = self.flange_sensors.measure()

    def step_wrench(self, arm: int) -> np.ndarray:
        """The wrench the flange applies to arm ``arm``'s tool at the end of this step (world
        frame, tool weight tared; force N, torque N m about the TCP): measured once per step,
        right after its physics, before ``after_step`` and the observation, reward and info
        read it (at ``reset``, before its readouts). A read-only view."""
        view = self._step_wrench[arm].view()
        view.flags.writeable = False
        return view

    def _render_for_human(self) -> None:
        if self.render_mode == "human":
            self.render()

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
        self._apply_tool_command(arm)

    def _apply_tool_command(self, arm: int) -> None:
        handles, command = self.arms[arm], float(self.tool_command[arm])
        if handles.gripper_actuator >= 0:
            self.data.ctrl[handles.gripper_actuator] = 0.5 * (command + 1.0) * FINGER_TRAVEL
        self.after_tool_command(arm, command)

    def _simulate(self, n_ticks: int) -> None:
        """The 1 kHz loop, ``n_ticks`` times: what the channel delivers, paths, both
        controllers, tick models, passivity observer, physics; the operator's delayed view of
        the replica is sampled at the channel's rate."""
        m, d = self.model, self.data
        work = self._tick_work(n_ticks)
        self.divergence.begin_step()
        if self._compiled_ticks:
            self._run_compiled_ticks(n_ticks, work)
        else:
            self._python_ticks(n_ticks, work)
        mujoco.mj_forward(m, d)  # the step-end sample for the channel is taken by _observation

    @property
    def _compiled_ticks(self) -> bool:
        """Whether the step's ticks run compiled (``tick_loop="compiled"`` and a link whose
        per-tick work is compiled: all but a person's device or a remote master)."""
        return self.tick_loop == "compiled" and self.link.runs_compiled

    def _run_compiled_ticks(self, n_ticks: int, work: TickWork) -> None:
        """The step's ticks as compiled runs between the ticks where the link has work (a
        delayed channel's arrivals and feedback samples; none over an ideal channel): at
        each, ``mj_step1``, the link's work, then the compiled run goes on from there."""
        m, d, link = self.model, self.data, self.link
        ticks, dt = work.ticks(), m.opt.timestep
        end = self._tick + n_ticks
        events = link.plan_compiled_step(self._tick, n_ticks)
        step1_done = False
        for event in (*events, end):
            if event > self._tick:
                ticks.run(self._model_address, self._data_address, event - self._tick, step1_done, d.time, dt, self._clock)
                self._tick, step1_done = event, False
            if event < end:
                mujoco.mj_step1(m, d)
                link.event_tick(event, d.time, self._replica_flat_observation)
                step1_done = True
        link.finish_compiled_step(end)

    def _python_ticks(self, n_ticks: int, work: TickWork) -> None:
        """The reference loop: each tick returns to Python between ``mj_step1`` and
        ``mj_step2``, where the link delivers the channel's packets and runs the master."""
        m, d = self.model, self.data
        link = self.link
        before_physics, after_physics = work.before, work.after
        direct, feedback = link.passes_through, link.has_feedback
        link_power = self.passivity.external_power
        wrench = self.flange_sensors.wrench  # F/T sensors as the last physics tick left them
        clock = self._clock
        for _ in range(n_ticks):
            mujoco.mj_step1(m, d)
            tick = self._tick
            if feedback and link.feedback_due(tick):  # the replica's state now, for the operator
                link.send_feedback(tick, self._replica_flat_observation())
            if direct:  # the paths are evaluated in before_physics, at this time
                clock[0] = d.time
            else:  # the references, into trajectory.reference, and the master's port powers
                link.reference(tick, d.time, wrench, link_power)
            before_physics()  # (paths), tool Jacobians, both controllers, tick models
            mujoco.mj_step2(m, d)
            # this step's F/T wrench, read once into flange_sensors.wrench: the observer's
            # (its velocities, the new ones, move each port over the tick, q' = q + dt v')
            # and the next tick's
            after_physics()
            self._tick += 1

    def _tick_work(self, n_ticks: int) -> TickWork:
        """Begin the step of every tick model; the tick's compiled work before ``mj_step2``
        (the paths at ``_clock`` when the env evaluates them itself, in the compiled loop
        the link's per-tick work (the simulated haptic master's coupling), the tool Jacobians,
        both arms' controllers into ``ctrl``, then ``xfrc_applied`` cleared and the tick
        models that have work this step) and after it (the F/T sensors, then the passivity
        observer on their reading)."""
        d = self.data
        models = []
        for tick_model in self.tick_models:
            tick_model.begin_step(n_ticks, self.np_random)
            call = tick_model.tick_call()
            if call is not None:
                models.append(call)
        if not models and self.tick_models:  # none has work this step: nothing adds to xfrc_applied
            d.xfrc_applied[:] = 0.0
        compiled = self._compiled_ticks
        link_calls = self.link.tick_calls(self.flange_sensors.wrench, self.passivity.external_power) if compiled else []
        # the tick models' and the link's arguments may change between steps; the rest's are the env's for life.
        # Keyed by identity: each TickWork holds its arguments, so their ids stay theirs while it is kept
        key = tuple((call.kernel, *map(id, call.arguments)) for call in [*link_calls, *models])
        if key not in self._tick_works:
            if len(self._tick_works) >= MAX_TICK_WORKS:  # arguments made anew each step: keep the cache bounded
                self._tick_works.clear()
            state = self.robot.state
            paths = [self.trajectory.evaluate_call(self._clock)] if self.link.passes_through or compiled else []
            control = self.controller.tick_call(state, self.trajectory.reference, d.ctrl, self._ctrl_index)
            before = [*paths, *link_calls, *self.robot.state_calls(mass=self.controller.reads_mass_matrix), control]
            if models:
                before += [KernelCall(clear, (d.xfrc_applied,)), *models]
            after = [self.flange_sensors.read_call(), self.passivity.tick_call(self.flange_sensors.wrench)]
            self._tick_works[key] = TickWork(before, after)
        return self._tick_works[key]

    # ------------------------------------------------------------------ readouts
    def tool_pose(self, arm: int) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and rotation matrix of arm ``arm``, world frame."""
        site = self.arms[arm].tcp_site
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    def flange_wrench(self, arm: int) -> np.ndarray:
        """Wrench the environment applies to the tool, at the F/T sensor, world axes (N, N m).

        The sensor reads the wrench the flange applies to the tool subtree; the tool's own
        weight is removed (as a tared real sensor would), inertial loads are not
        (:class:`telecoop_envs.core.ft_sensors.FlangeWrenchSensors`).
        """
        return self.flange_sensors.measure()[arm].copy()

    def _write_robot_observation(self, out: np.ndarray, wrench: np.ndarray) -> None:
        """The robot's fields of the replica observation into their slices of ``out``, with
        ``wrench`` (n_arms, 6) as the F/T readings."""
        d = self.data
        for i, (arm, s) in enumerate(zip(self.arms, self._robot_slices, strict=True)):
            site, nominal = arm.tcp_site, self.nominal_rotations[i]
            out[s.joint_pos] = d.qpos[arm.qpos_index]
            out[s.joint_vel] = d.qvel[arm.dof_index]
            out[s.tcp_pos] = d.site_xpos[site]
            orientation_error_into(d.site_xmat[site].reshape(3, 3), nominal, out[s.tcp_rot])
            setpoint_position, setpoint_rotation = self.link.setpoint(i)
            out[s.setpoint_pos] = setpoint_position
            orientation_error_into(np.ascontiguousarray(setpoint_rotation), nominal, out[s.setpoint_rot])
            out[s.flange_wrench] = wrench[i]
            out[s.tool_command] = self.tool_command[i]

    def _replica_flat_observation(self, wrench: np.ndarray | None = None) -> np.ndarray:
        """The replica side's observation fields, flat (what crosses the feedback channel),
        with the F/T readings ``wrench`` (default: measured now, as inside a step)."""
        layout = self._replica_layout
        observation = np.empty(layout.size)
        self._write_robot_observation(observation, self.flange_sensors.measure() if wrench is None else wrench)
        layout.write(observation, self.task_observation())
        return observation

    def _observation(self) -> Observation:
        """The operator's observation: the replica's fields as the channel delivers them
        (the true ones with the step's wrench), plus local fields."""
        truth = self._replica_flat_observation(self._step_wrench)
        if self.link.feedback_due(self._tick):  # this tick's sample, built once for both uses
            self.link.send_feedback(self._tick, truth)
        replica = self.link.delivered_observation(self._tick, truth)
        layout = self.observation_layout
        observation: Observation
        if layout.mode == "flat":  # the replica's fields come first, in their order
            flat = np.empty(layout.size)
            flat[: replica.shape[0]] = replica
            layout.write(flat, self.link.local_observation())
            observation = flat
        else:
            observation = layout.build({**self._replica_layout.unpack(replica), **self.link.local_observation()})
        self._last_observation = observation
        return observation

    def pose_errors(self, positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) from each TCP to the given world poses
        (``positions`` (n_arms, 3), ``rotations`` (n_arms, 3, 3))."""
        return self.robot.pose_errors(positions, rotations)

    def tracking_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) between the TCP and its controller's desired
        pose (the via-point path, or the haptic master's mapped pose)."""
        ref = self.trajectory.evaluate(self.data.time)
        self.link.override_reference(ref)
        return self.pose_errors(ref.position, ref.rotation)

    def _info(self) -> dict[str, Any]:
        position_error, angle_error = self.tracking_errors()
        info: dict[str, Any] = {"time": float(self.data.time), "diverged": False, "failure": None}
        phase = self.controller.phase  # a new array, for all arms
        for i, arm in enumerate(self.arms):
            info[arm.name] = {
                "tracking_error_pos": float(position_error[i]),
                "tracking_error_rot": float(angle_error[i]),
                "flange_wrench": self._step_wrench[i].copy(),  # measured once, after the physics
                "commanded_wrench": self.controller.wrench[i].copy(),
                "phase": phase[i],
                "torque": self.controller.torque[i].copy(),
                **self.controller.arm_info(i),
            }
        info["passivity"] = self.passivity.report()
        info.update(self.link.info())
        info.update(self.task_info())
        return info

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an RGB image of the render camera; ``depth_array``: its depth map,
        m; ``human``: the scene shown in MuJoCo's passive viewer (opened on the first call;
        it needs a display); None without a render mode."""
        return None if self._renderer is None else self._renderer.render()

    @property
    def viewer_closed(self) -> bool:
        """``render_mode="human"``: whether the person has closed the viewer's window (False
        before it opens, and in every other mode)."""
        return self._renderer is not None and self._renderer.viewer_closed

    def coworker_visuals(self) -> list[CoworkerVisual]:
        """Hook: what a rendered frame shows of the task's co-workers (none by default)."""
        return []

    def _on_viewer_key(self, keycode: int) -> None:
        if self.viewer_key_callback is not None:
            self.viewer_key_callback(keycode)

    def _overlays(self) -> list[ArmOverlay]:
        ref = self.trajectory.reference
        return [
            ArmOverlay(
                tcp=self.data.site_xpos[arm.tcp_site].copy(),
                reference=ref.position[i].copy(),
                goal=self.trajectory.goal_position[i].copy(),
                measured_force=self._step_wrench[i, :3].copy(),
                commanded_force=self.controller.wrench[i, :3].copy(),
            )
            for i, arm in enumerate(self.arms)
        ]

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()


def _without_data(info: dict[str, Any]) -> dict[str, Any]:
    """``info`` with every float (a Python or NumPy float, or a float array) replaced by
    NaN, at any depth; other values as they are."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out[key] = _without_data(value)
        elif isinstance(value, float | np.floating):
            out[key] = float("nan")
        elif isinstance(value, np.ndarray) and np.issubdtype(value.dtype, np.floating):
            out[key] = np.full_like(value, np.nan)
        else:
            out[key] = value
    return out
