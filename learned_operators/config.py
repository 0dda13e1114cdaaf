"""A training run's configuration: what ``train`` needs, validated, saved next to the
checkpoint as ``config.json`` so that ``--config`` reruns it."""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import tomllib

import telecoop_envs
from scripted_operators.registry import OPERATORS_BY_NAME
from telecoop_envs.goal_conditioned import GOAL_REWARDS
from telecoop_envs.threaded_vector_env import threads_pay_off

ALGORITHMS = ("ppo", "sac")
VEC_ENV_NAMES = ("auto", "subproc", "threaded", "ray")  # how several training envs run (learned_operators.training_envs.VEC_ENVS)
HYPERPARAMS_FILE = pathlib.Path(__file__).with_name("hyperparams.toml")
# the hyperparameter keys the runner itself reads (the others go to the algorithm)
RUN_KEYS = (
    "n_envs",
    "vec_env",
    "n_timesteps",
    "normalize",
    "exclude_observations",
    "residual_scale",
    "residual_operator",
    "log_std_final",
    "privileged_critic",
    "decision_interval",
    "demonstrations",
    "goal_reward",
)
# The SB3 replay buffers a config may name (``replay_buffer_class``, a string in JSON).
REPLAY_BUFFERS = ("HerReplayBuffer",)


@dataclass(frozen=True)
class DemonstrationConfig:
    """What to record and how to clone it.

    The demonstrations come from a live scripted ``operator`` or from a recorded Minari
    ``dataset`` (:mod:`learned_operators.datasets`: any operator, a person's included),
    exactly one of the two.

    Attributes:
        operator: the demonstrator, a name of :data:`scripted_operators.registry.OPERATORS_BY_NAME`.
        operator_kwargs: its keyword arguments (e.g. ``lead_time``, s).
        dataset: a local Minari dataset of the run's env; its episodes are replayed from
            their seeds in the env the dataset recorded (its kwargs, not the run's
            variants), and each recorded action is the demonstrated one.
        replay: with a dataset, replay its episodes and check that they revisit the
            recorded states (True), or learn from the recorded observations as they are,
            stepping no env (False). False is for a dataset no env can replay exactly: a
            person's session (``telecoop teleop --dataset``), whose replay with the
            simulated hand stays within millimetres of the person's path but not on it.
            Without a replay there is no privileged observation to give a privileged critic.
        episodes: episodes recorded per env variant of the run (seeds 5000...); with a
            dataset, its first ``episodes`` episodes.
        epochs: passes of behaviour cloning over the recording.
        batch_size: decisions per gradient step.
        learning_rate: Adam's step size for the cloning.
        holdout: share of the episodes kept out of the fit, to report how well the clone
            generalises (0 <= holdout < 1).
        noise: standard deviation, in the policy's action units, of Gaussian noise added
            to each executed decision (not to the recorded one), drawn from a generator
            seeded by the episode's seed. This is DART (Laskey et al., CoRL 2017): the
            recording then visits the states the noisy policy of RL's first rollouts will,
            and its observation statistics are theirs. Without it, a field the
            demonstrator holds constant (an echo of its own command, such as
            ViaPointReach's ``tool_command``) gets a variance of almost zero, and the
            first noisy rollout's update of the normalisation throws the clone's input
            far off (measured: the clone's fit fell from 0.77 to 0.11 of the variance).
            The default, 1, is the exploration noise of PPO's default ``log_std_init`` of 0.
            A dataset's states are the recorded ones, so with a dataset it must be 0.
    """

    operator: str | None = None
    operator_kwargs: dict[str, Any] = field(default_factory=dict)
    dataset: str | None = None
    episodes: int = 40
    epochs: int = 100
    batch_size: int = 256
    learning_rate: float = 1e-3
    holdout: float = 0.1
    noise: float = 1.0
    replay: bool = True

    def __post_init__(self) -> None:
        if (self.operator is None) == (self.dataset is None):
            raise ValueError("demonstrations come from an operator or from a dataset: give exactly one")
        if not isinstance(self.replay, bool):
            raise ValueError(f"demonstrations.replay must be true or false, got {self.replay!r}")
        if not self.replay and self.dataset is None:
            raise ValueError("demonstrations.replay = false is for a dataset: a live operator is always played")
        if self.dataset is not None:
            if self.noise != 0.0:
                raise ValueError("a dataset's states are the recorded ones: demonstrations.noise must be 0 with a dataset")
            return
        if self.operator not in OPERATORS_BY_NAME:
            raise ValueError(f"unknown demonstrator {self.operator!r}; choose one of {sorted(OPERATORS_BY_NAME)}")
        if not isinstance(self.operator_kwargs, dict):
            raise ValueError(f"operator_kwargs must be a dict, got {self.operator_kwargs!r}")
        for name in ("episodes", "epochs", "batch_size"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"demonstrations.{name} must be an integer >= 1, got {value!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0.0):
            raise ValueError(f"demonstrations.learning_rate must be > 0, got {self.learning_rate!r}")
        if not (math.isfinite(self.holdout) and 0.0 <= self.holdout < 1.0):
            raise ValueError(f"demonstrations.holdout must be in [0, 1), got {self.holdout!r}")
        if not (math.isfinite(self.noise) and self.noise >= 0.0):
            raise ValueError(f"demonstrations.noise must be >= 0, got {self.noise!r}")

    @classmethod
    def from_dict(cls, value: Any) -> DemonstrationConfig:
        """The config of a run's ``hyperparams.demonstrations`` (unknown keys are an error)."""
        if not isinstance(value, dict):
            raise ValueError(f"demonstrations must be a table of {[f.name for f in fields(cls)]}, got {value!r}")
        unknown = sorted(set(value) - {f.name for f in fields(cls)})
        if unknown:
            raise ValueError(f"unknown demonstrations key(s) {unknown}; known: {[f.name for f in fields(cls)]}")
        return cls(**value)


@dataclass(frozen=True)
class TrainConfig:
    """One training run.

    Attributes:
        env_id: a registered TeleCoop id.
        algo: "ppo" or "sac".
        env_kwargs: the env's constructor kwargs (controller, action mode, delay...).
        hyperparams: the algorithm's constructor kwargs plus the runner's keys (defaults
            from ``hyperparams.toml``): ``n_envs``, ``vec_env`` (how several envs run:
            "threaded", threads of this process, :mod:`learned_operators.threaded_vec_env`;
            "subproc", SB3's ``SubprocVecEnv``, one process each; "ray", a Ray actor each,
            on a local Ray or the cluster ``RAY_ADDRESS`` names
            (:mod:`learned_operators.ray_vec_env`); "auto", the default:
            threads in the via-point modes, processes in the haptic and shared modes
            (:func:`telecoop_envs.threaded_vector_env.threads_pay_off`); the same
            results either way), ``n_timesteps``, ``normalize``, and what
            the policy sees and does (:mod:`learned_operators.policy_input`):
            ``exclude_observations`` (field patterns it does not see) and
            ``residual_scale`` (> 0: it corrects the scripted operator's action by up to
            this much per component; 0 or absent: it acts alone), ``residual_operator``
            (the scripted operator it corrects, a name of
            :data:`scripted_operators.registry.OPERATORS_BY_NAME`; absent: the env's own
            scripted operator); and, for PPO,
            ``log_std_final``: the exploration noise's log standard deviation is then not
            learned but annealed linearly from ``policy_kwargs.log_std_init`` (SB3's
            default 0) to this value over ``n_timesteps``, so that the noisy policy PPO
            improves converges on the deterministic one it is evaluated as; and, for PPO,
            ``privileged_critic``: the critic also sees the env's
            ``privileged_observation()`` (e.g. the next random targets), the actor does
            not (:mod:`learned_operators.privileged_critic`); ``decision_interval``: env
            steps per decision of the policy, its action held in between (default 1);
            ``goal_reward`` ("sparse" or "dense"; absent: none): the policy sees the
            task's goal-conditioned observation and learns on that goal reward
            (:mod:`telecoop_envs.goal_conditioned`), for hindsight experience replay
            (``replay_buffer_class = "HerReplayBuffer"``, SAC; its
            ``replay_buffer_kwargs`` as SB3 takes them).
        seed: seeds the envs (``seed + i`` for env i) and the algorithm.
        eval_freq: env steps between evaluations (the best checkpoint is kept).
        eval_episodes: episodes per evaluation (the selection seeds 1000...).
        env_kwargs_per_env: optional variants of the env: training env ``i`` runs
            ``env_kwargs`` updated with entry ``i % len`` (e.g. one channel delay per
            worker, so that one policy trains under several; domain randomisation over
            the workers). ``n_envs`` must be a multiple of its length, so each variant
            gets the same share of the samples. The evaluations during training then run
            every variant (:attr:`evaluation_env_kwargs`), so the best checkpoint is the
            best over all of them.
    """

    env_id: str
    algo: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    eval_freq: int = 5_000
    eval_episodes: int = 3
    env_kwargs_per_env: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.env_id not in telecoop_envs.ENVIRONMENTS:
            raise ValueError(f"unknown env id {self.env_id!r}; choose one of {sorted(telecoop_envs.ENVIRONMENTS)}")
        if self.algo not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {self.algo!r}; choose one of {ALGORITHMS}")
        if self.eval_freq < 1 or self.eval_episodes < 1:
            raise ValueError("eval_freq and eval_episodes must be >= 1")
        if int(self.hyperparams.get("n_envs", 1)) < 1 or int(self.hyperparams.get("n_timesteps", 1)) < 1:
            raise ValueError("n_envs and n_timesteps must be >= 1")
        if self.hyperparams.get("vec_env", "auto") not in VEC_ENV_NAMES:
            raise ValueError(f"unknown vec_env {self.hyperparams['vec_env']!r}; choose one of {VEC_ENV_NAMES}")
        exclude = self.hyperparams.get("exclude_observations", [])
        if not (isinstance(exclude, list | tuple) and all(isinstance(p, str) for p in exclude)):
            raise ValueError(f"exclude_observations must be a list of field patterns, got {exclude!r}")
        scale = self.hyperparams.get("residual_scale", 0.0)
        if not (isinstance(scale, int | float) and math.isfinite(scale) and scale >= 0.0):
            raise ValueError(f"residual_scale must be a finite number >= 0, got {scale!r}")
        base = self.hyperparams.get("residual_operator")
        if base is not None:
            if not isinstance(base, str) or base not in OPERATORS_BY_NAME:
                raise ValueError(f"unknown residual_operator {base!r}; choose one of {sorted(OPERATORS_BY_NAME)}")
            if not scale:
                raise ValueError("residual_operator names the operator a residual corrects: it needs residual_scale > 0")
        final = self.hyperparams.get("log_std_final")
        if final is not None:
            if self.algo != "ppo" or self.hyperparams.get("use_sde", False):
                raise ValueError("log_std_final anneals PPO's state-independent exploration noise: PPO without use_sde only")
            if not (isinstance(final, int | float) and math.isfinite(final)):
                raise ValueError(f"log_std_final must be a finite number, got {final!r}")

        interval = self.hyperparams.get("decision_interval", 1)
        if not (isinstance(interval, int) and not isinstance(interval, bool) and interval >= 1):
            raise ValueError(f"decision_interval must be an integer >= 1 env steps, got {interval!r}")
        privileged = self.hyperparams.get("privileged_critic", False)
        if not isinstance(privileged, bool):
            raise ValueError(f"privileged_critic must be true or false, got {privileged!r}")
        if privileged and self.algo != "ppo":
            raise ValueError("privileged_critic gives PPO's state-value critic the privileged observation: PPO only")
        goal = self.hyperparams.get("goal_reward")
        if goal is not None:
            if goal not in GOAL_REWARDS:
                raise ValueError(f"unknown goal_reward {goal!r}; choose one of {GOAL_REWARDS}")
            if scale or privileged or "demonstrations" in self.hyperparams:
                raise ValueError(
                    "goal_reward relabels the goal the policy sees: a residual's scripted base, a privileged critic and "
                    "demonstrations read the task's own goal, so none of them goes with it"
                )
        buffer = self.hyperparams.get("replay_buffer_class")
        if buffer is not None:
            if self.algo == "ppo" or buffer not in REPLAY_BUFFERS:
                raise ValueError(
                    f"replay_buffer_class is an off-policy algorithm's, one of {REPLAY_BUFFERS}; got {buffer!r} for {self.algo}"
                )
            if goal is None:
                raise ValueError("HerReplayBuffer relabels goals: it needs goal_reward")
            decisions = telecoop_envs.ENVIRONMENTS[self.env_id][1] // int(self.hyperparams.get("decision_interval", 1))
            if int(self.hyperparams.get("learning_starts", 100)) <= decisions:  # SAC's default learning_starts: 100
                raise ValueError(
                    f"HerReplayBuffer relabels with goals of finished episodes: learning_starts must exceed an episode's "
                    f"{decisions} decisions"
                )
        if "demonstrations" in self.hyperparams:
            DemonstrationConfig.from_dict(self.hyperparams["demonstrations"])
            if self.algo != "ppo":
                raise ValueError("demonstrations are cloned into PPO's Gaussian policy: PPO only")
        variants = self.env_kwargs_per_env
        if not (isinstance(variants, list) and all(isinstance(v, dict) and all(isinstance(k, str) for k in v) for v in variants)):
            raise ValueError(f"env_kwargs_per_env must be a list of env kwargs dicts, got {variants!r}")
        if variants and int(self.hyperparams.get("n_envs", 1)) % len(variants):
            raise ValueError(f"n_envs ({self.hyperparams.get('n_envs', 1)}) must be a multiple of the {len(variants)} env_kwargs_per_env")

    @property
    def evaluation_env_kwargs(self) -> list[dict[str, Any]]:
        """The env kwargs each evaluation during training runs: ``env_kwargs`` with each
        variant's, or ``env_kwargs`` alone."""
        return [{**self.env_kwargs, **variant} for variant in self.env_kwargs_per_env] or [dict(self.env_kwargs)]

    @property
    def vec_env(self) -> str:
        """How the run's envs step when there are several: "threaded" or "subproc" (the
        hyperparameter ``vec_env``, "auto" resolved)."""
        chosen = str(self.hyperparams.get("vec_env", "auto"))
        if chosen != "auto":
            return chosen
        n_envs = int(self.hyperparams.get("n_envs", 1))
        modes = {self.worker_env_kwargs(rank).get("action_mode", "via_point") for rank in range(n_envs)}
        return "threaded" if all(map(threads_pay_off, modes)) else "subproc"

    def worker_env_kwargs(self, rank: int) -> dict[str, Any]:
        """The kwargs of training env ``rank``: ``env_kwargs`` with its variant's."""
        variant = self.env_kwargs_per_env[rank % len(self.env_kwargs_per_env)] if self.env_kwargs_per_env else {}
        return {**self.env_kwargs, **variant}

    @property
    def log_std_schedule(self) -> tuple[float, float] | None:
        """(initial, final) log standard deviation of the annealed exploration noise, or
        None where the noise is learned."""
        final = self.hyperparams.get("log_std_final")
        if final is None:
            return None
        initial = float(self.hyperparams.get("policy_kwargs", {}).get("log_std_init", 0.0))
        return initial, float(final)

    @property
    def exclude_observations(self) -> tuple[str, ...]:
        return tuple(self.hyperparams.get("exclude_observations", ()))

    @property
    def residual_scale(self) -> float:
        return float(self.hyperparams.get("residual_scale", 0.0))

    @property
    def residual_operator(self) -> str | None:
        return self.hyperparams.get("residual_operator")

    @property
    def privileged_critic(self) -> bool:
        return bool(self.hyperparams.get("privileged_critic", False))

    @property
    def decision_interval(self) -> int:
        return int(self.hyperparams.get("decision_interval", 1))

    @property
    def goal_reward(self) -> str | None:
        return self.hyperparams.get("goal_reward")

    @property
    def demonstrations(self) -> DemonstrationConfig | None:
        """The demonstrations the policy is cloned on before RL, or None."""
        value = self.hyperparams.get("demonstrations")
        return None if value is None else DemonstrationConfig.from_dict(value)

    @property
    def policy_input_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :class:`~learned_operators.policy_input.PolicyInput`."""
        return {
            "exclude": self.exclude_observations,
            "residual_scale": self.residual_scale,
            "residual_operator": self.residual_operator,
            "privileged": self.privileged_critic,
            "decision_interval": self.decision_interval,
            "goal_reward": self.goal_reward,
        }

    @property
    def shapes_policy_input(self) -> bool:
        """Whether the policy's input or action differs from the env's (selection,
        residual, privileged entries, held decisions or a goal: :class:`~learned_operators.policy_input.PolicyInput`)."""
        return (
            bool(self.exclude_observations)
            or self.residual_scale > 0.0
            or self.privileged_critic
            or self.decision_interval > 1
            or self.goal_reward is not None
        )

    @property
    def algorithm_kwargs(self) -> dict[str, Any]:
        """The hyperparameters the algorithm's constructor takes."""
        return {k: v for k, v in self.hyperparams.items() if k not in RUN_KEYS}

    def save(self, folder: pathlib.Path) -> pathlib.Path:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "config.json"
        path.write_text(json.dumps(asdict(self), indent=2))
        return path

    @classmethod
    def load(cls, path: pathlib.Path) -> TrainConfig:
        """A config saved by :meth:`save` (unknown keys are an error, naming them)."""
        data = json.loads(pathlib.Path(path).read_text())
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown config key(s) {unknown} in {path}; known: {sorted(known)}")
        return cls(**data)


def default_hyperparams(env_id: str, algo: str, path: pathlib.Path = HYPERPARAMS_FILE) -> dict[str, Any]:
    """The hyperparameters of ``env_id`` and ``algo`` from the table file (the default
    table where the env has none)."""
    tables = tomllib.loads(path.read_text())
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {ALGORITHMS}")
    return dict(tables.get(env_id, {}).get(algo, tables["default"][algo]))
