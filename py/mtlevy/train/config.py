"""The job's settings: :class:`TrainConfig` (every field a ``mtlevy train`` flag), the presets, and
:func:`job_config`, the one place that decides what a job in ``out`` runs with (fresh, overwritten or
resumed) before anything is set up."""

from __future__ import annotations

import dataclasses
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal, get_args, get_origin, get_type_hints

import numpy as np
import tyro

from mtlevy.explorer import DEFAULTS as EXPLORER  # MT-Lévy's defaults: the Rust core's (the paper's)
from mtlevy.settings import (
    EZ_EPSILON,
    EZ_MU,
    METHODS,
    SAC,
    CriticKind,
    Device,
    ExplorerBackend,
    LearningStarts,
    LogStdBound,
    MatmulPrecision,
    ObsNorm,
    Physics,
    QmpScore,
    ReplaySampling,
    Reward,
    Shard,
    TanhLogp,
    WeightInit,
)
from mtlevy.train.job_files import CHECKPOINT, CONFIG, holds_job, read_meta

if TYPE_CHECKING:
    from mtlevy.agents import mhsac


@dataclass
class TrainConfig:
    """Train multi-head SAC with MT-Lévy (or a baseline) on Meta-World MT10. Defaults: the paper's."""

    method: tuple[str, ...] = ("mt-levy",)
    """Exploration methods, trained side by side, each with every seed: mhsac, mt-levy,
    mt-levy-no-sharing, mt-levy-no-levy, mt-levy-no-sr, ez-greedy, qmp."""
    seeds: tuple[int, ...] = (0,)
    """Seeds; every method runs once per seed."""
    reward: Reward = "dense"
    """Reward setting. sparse: the paper's sparse MDP: an episode ends at its first success (training
    and evaluation), reward 1 on that terminal transition, else 0; bounded critic, initial temperature
    0.001 (unless ``init_temperature`` says otherwise; the authors preset: 0.1)."""
    steps: int = 20_000_000
    """Env steps per run, all tasks together."""
    out: Path = Path("runs/train")
    """Output folder (config, checkpoint, metrics, summary)."""
    resume: bool = False
    """Continue the run in ``out`` from its checkpoint (its saved config; ``steps`` may be raised)."""
    overwrite: bool = False
    """Start afresh in an ``out`` that already holds a run (its logs and checkpoint are replaced)."""
    device: Device = "cpu"
    """Where the simulation and JAX run."""
    physics: Physics = "auto"
    """MT10/MT50's physics (``mtlevy.envs.physics``; the task logic is the same): mujoco (C MuJoCo, each
    world its own MjData, on the CPU), warp (MuJoCo Warp, CUDA or CPU), auto: mujoco on the CPU, warp
    on CUDA."""
    env: Annotated[Literal["mt10", "mt50", "toy"], tyro.conf.arg(aliases=("--benchmark",))] = "mt10"
    """Environment (also --benchmark): Meta-World's MT10 or MT50 (on the physics of ``--physics``), or the
    point-mass toy (``mtlevy.toy``)."""
    envs_per_task: int = 1
    """Envs per task per run (the paper: 1)."""
    horizon: int = EXPLORER["horizon"]
    """Episode length (the paper's, which MT-Lévy's hold cap is a fraction of)."""
    toy_tasks: int = 4
    """Number of tasks of the toy env."""
    batch_size: int | None = None
    """Rows per gradient update, all tasks together (equal per task); None: 128 x T."""
    updates_per_step: int = 1
    """Gradient updates per vector step (run in one lax.scan)."""
    update_first: bool = False
    """Each vector step's updates sample the replay before the step's transitions are added, so the
    learner runs while the envs step (beside the simulation on a GPU, or on other CPU cores); off:
    the authors' order, add then update (the batch may then draw the newest transition)."""
    warmup_steps: int = 1000
    """Vector steps of uniform random actions before the first update; no exploration method decides
    during them (the authors' loop calls its strategy only after them), so none starts a bout there."""
    replay_capacity: int = 1_000_000
    """Replay capacity per run (split evenly between tasks; capped at the run's total transitions)."""
    gamma: float = SAC.gamma
    """Discount."""
    tau: float = SAC.tau
    """Target network update rate."""
    actor_lr: float = SAC.actor_lr
    """Actor learning rate (Adam)."""
    critic_lr: float = SAC.critic_lr
    """Critic learning rate (Adam)."""
    alpha_lr: float = SAC.alpha_lr
    """Temperature learning rate (Adam)."""
    init_temperature: float | None = None
    """Initial per-task temperature; None: 0.1 dense, 0.001 sparse (the paper's Table I, as this
    project reads it); the authors' code starts at 0.1 in both (``init_temp``, their only value)."""
    hidden: tuple[int, ...] = SAC.hidden
    """Hidden widths of the shared trunks (actor and critics)."""
    # ----------------------------------------- many envs per task (the scale preset; defaults: off)
    critic_hidden: tuple[int, ...] | None = None
    """Hidden widths of the critics' trunk; None: ``hidden``."""
    obs_norm: ObsNorm = "none"
    """Running observation normalisation, (obs - mean) / (std + 0.01) clipped to [-10, 10], from
    every observation the run's envs have seen: none, shared (one mean and std for all tasks) or
    task (one per task). The replay keeps raw observations; each update normalises with the current
    statistics."""
    n_step: int = 1
    """Return horizon of the critic's target: the discounted rewards of up to n steps of the same env,
    cut at the episode's end, then the bootstrap (1: one-step SAC)."""
    replay_per_env: int | None = None
    """Replay slots per env (capacity = this x envs per run, capped at the run's transitions); None:
    ``replay_capacity``."""
    critic: CriticKind = "mse"
    """The critics: mse (one value per task head, squared TD error) or c51 (per task head a
    categorical distribution over --num-atoms atoms on [--v-min, --v-max], cross-entropy against the
    projected distributional target with SAC's entropy term; the actor maximises its mean)."""
    num_atoms: int = 101
    """C51: atoms per head."""
    v_min: float | None = None
    """C51: the support's lower end; None: 0 with the bounded critic (sparse: returns in [0, 1]),
    else -10 (FastTD3's Meta-World support, for normalised rewards: --reward-norm)."""
    v_max: float | None = None
    """C51: the support's upper end; None: 1 with the bounded critic, else 10."""
    actor_layer_norm: bool = False
    """LayerNorm before each ReLU of the actor's trunk."""
    critic_layer_norm: bool = False
    """LayerNorm before each ReLU of the critics' trunk."""
    weight_decay: float = 0.0
    """AdamW's weight decay on the actor and critics (0: Adam, the paper's)."""
    log_std_min: float = SAC.log_std_min
    """Lower bound of the actor's log-std."""
    log_std_max: float = SAC.log_std_max
    """Upper bound of the actor's log-std."""
    reward_norm: bool | None = False
    """Per-task reward normalisation: each env's running discounted return, per task its running std
    and max |return|; an update divides a task's rewards by max(std, max / 10) (the replay keeps raw
    rewards). Not with the bounded critic (its returns lie in [0, 1] already); None: on unless the
    critic is bounded (on for dense rewards, off for sparse)."""
    stagger_starts: bool = False
    """At the job's start each env's episode-step counter starts uniform on [0, horizon), so its first
    episode is cut short and a task's envs do not all end their episodes in the same vector step."""
    time_limit: float = 0.0
    """Wall seconds this process may train (0: no limit): past it the job ends as at its last step
    (final evaluation, checkpoint, summary, plots) and ``--resume`` continues it to ``steps``."""
    matmul_precision: MatmulPrecision = "tensorfloat32"
    """The networks' matmuls: tensorfloat32 (JAX's default: TF32 tensor cores on NVIDIA GPUs, float32
    on the CPU), float32 (the authors' PyTorch default on any device), or bfloat16 inputs with float32
    sums."""
    bounded_critic: bool | None = None
    """Sigmoid-bounded critic, Q in [0, 1]; None: on for sparse rewards."""
    log_std_bound: LogStdBound = "tanh"
    """How the actor bounds its log-std to [log_std_min, log_std_max]: tanh (the authors' squash,
    min + (max - min) (tanh(x) + 1) / 2: a fresh actor starts at the middle, -9 for [-20, 2]) or clip
    (a hard clip of x)."""
    neighbors: str | None = None
    """MT-Lévy's neighbour order: paper (the paper's MT10 ranking, mtlevy.task_metadata.PAPER_NEIGHBORS),
    care (distances between CARE's RoBERTa embeddings, shipped for all fifty MT50 tasks; on MT10 the
    same order as paper), minilm (the shipped MiniLM embeddings, MT10), or a .npy/.json embeddings file
    (see mtlevy.task_metadata.load_embeddings); None: paper on MT10, care on MT50 (the toy env ranks its
    tasks by goal direction)."""
    eval_every: int = 200_000
    """Env steps per run between evaluations (0: only at the end)."""
    eval_episodes: int = 10
    """Evaluation episodes per task (mean action; success at any step)."""
    checkpoint_every: int = 500_000
    """Env steps per run between checkpoints (also written at the end)."""
    log_every: int = 20_000
    """Env steps per run between training-metric rows."""
    ez_epsilon: float = EZ_EPSILON
    """ez-greedy: probability of starting a random-action bout."""
    ez_mu: float = EZ_MU
    """ez-greedy: exponent of the zeta law of bout durations."""
    levy_alpha: float = 1.0 + EXPLORER["alpha_offset"]
    """mt-levy-no-sr: the fixed Lomax tail shape (>= 1; the default: MT-Lévy's at success rate 0)."""
    reset_counter: bool = EXPLORER["reset_counter"]
    """MT-Lévy: restart an env's hold counter when its episode starts (the paper); --no-reset-counter:
    the authors' code, whose counter carries over episode boundaries."""
    qmp_score: QmpScore = "own"
    """qmp: score head j's proposal with the env's own task critic Q_i (QMP) or with Q_j."""
    # The authors' code where it differs from the paper's text (each on its own; --preset authors: all).
    weight_init: WeightInit = "lecun-normal"
    """Initial weights of every layer: lecun-normal (flax's default, variance 1 / fan_in) or
    xavier-uniform (the authors' code, variance 2 / (fan_in + fan_out)); biases start at zero."""
    tanh_logp: TanhLogp = "exact"
    """The tanh squash's term of the log-prob: exact (log(1 - tanh(u)^2) in a stable form) or epsilon
    (the authors' log(1 - tanh(u)^2 + 1e-6), floored at -13.8 where actions saturate)."""
    learning_starts: LearningStarts = "warmup"
    """When updates start: warmup (after the warm-up's random steps) or batch (the authors' code: as
    soon as the replay holds batch_size transitions, MT10's vector step 128, while actions stay random
    for the warm-up)."""
    replay_sampling: ReplaySampling = "per-task"
    """How a batch is drawn: per-task (batch_size / T rows from each task, with replacement) or shared
    (the authors' code: batch_size rows uniformly without replacement from all stored rows together)."""
    gate_every_step: bool = EXPLORER["gate_every_step"]
    """MT-Lévy: check the gate every step, mid-bout too (the authors' code): while rho_i >= rho_bar an
    env acts fresh with its own head even during a bout; off: a bout runs its course."""
    explorer_backend: ExplorerBackend = "cpu"
    """Backend of the Rust explorer (cpu, wgpu, auto)."""
    devices: int | None = None
    """Local JAX devices to shard over; None: the most that evenly split the job (printed)."""
    shard: Shard = "runs"
    """What the devices split: whole runs (no communication), or each run's envs and batch (data
    parallel, gradients all-reduced; envs_per_task, batch rows per task and eval_episodes must divide)."""
    distributed: bool = False
    """Call jax.distributed.initialize() first (several hosts; its settings from the environment)."""
    progress: bool = True
    """Show a progress bar."""
    plot: bool = True
    """Write learning-curve PNGs to ``out/plots`` at the end (``mtlevy plot``)."""
    verbose: bool = False
    """Show the libraries' own messages (Warp's banner and module loads, XLA's warnings)."""
    keep_prev_checkpoint: bool = True
    """Keep the checkpoint before the newest as ``checkpoint.prev.npz`` (a hard link: the disk holds
    both until the next write); --no-keep-prev-checkpoint keeps only the newest (half the disk)."""

    # ---------------------------------------------------------------------------------- derived
    @property
    def n_tasks(self) -> int:
        from mtlevy.task_metadata import BENCHMARKS

        return len(BENCHMARKS[self.env]) if self.env in BENCHMARKS else self.toy_tasks

    @property
    def envs_per_run(self) -> int:
        return self.n_tasks * self.envs_per_task

    @property
    def vector_steps(self) -> int:
        return self.steps // self.envs_per_run

    @property
    def batch_per_task(self) -> int:
        return SAC.batch_per_task if self.batch_size is None else self.batch_size // self.n_tasks

    @property
    def first_update_step(self) -> int:
        """The vector step (counted from 0) that makes the first update, as ``learning_starts`` says:
        the one after the warm-up, or the first whose update finds ``batch_size`` transitions stored
        (the step's own included unless ``update_first``)."""
        if self.learning_starts == "warmup":
            return self.warmup_steps
        rows = self.batch_per_task * self.n_tasks
        return max(-(-rows // self.envs_per_run) - int(not self.update_first), int(self.update_first))

    @property
    def bounded(self) -> bool:
        """Whether the critic is bounded to [0, 1] (``bounded_critic``; None: sparse rewards)."""
        return self.reward == "sparse" if self.bounded_critic is None else self.bounded_critic

    @property
    def normalises_rewards(self) -> bool:
        """Whether updates see per-task normalised rewards (``reward_norm``; None: unless bounded)."""
        return not self.bounded if self.reward_norm is None else self.reward_norm

    @property
    def support(self) -> tuple[float, float]:
        """C51's support ``(v_min, v_max)``, the defaults resolved (see the fields)."""
        lo, hi = (0.0, 1.0) if self.bounded else (-10.0, 10.0)
        return (lo if self.v_min is None else self.v_min, hi if self.v_max is None else self.v_max)

    @property
    def replay_per_task(self) -> int:
        """Replay slots per task of a run: the capacity's share, capped at the task's transitions;
        with ``n_step > 1`` a whole number of vector steps (n-step targets step through the ring by
        ``envs_per_task`` slots)."""
        E = self.envs_per_task
        share = (
            self.replay_capacity // self.n_tasks if self.replay_per_env is None else self.replay_per_env * E
        )
        slots = min(share, self.vector_steps * E)
        if self.n_step > 1:
            slots -= slots % E
        return max(1, slots)

    def validate(self) -> None:
        """Raises ValueError naming the field of a bad setting."""
        if not self.method:
            raise ValueError("method: give at least one method")
        for m in self.method:
            if m not in METHODS:
                raise ValueError(f"method: unknown method {m!r}; expected one of {', '.join(METHODS)}")
        for name, choices in _CHOICES.items():  # every field typed with a choice list (a Literal)
            if getattr(self, name) not in choices:
                raise ValueError(f"{name}: must be one of {', '.join(choices)}, got {getattr(self, name)!r}")
        if len(set(self.method)) != len(self.method):
            raise ValueError(f"method: repeated method in {self.method}")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or min(self.seeds) < 0:
            raise ValueError(f"seeds: need distinct non-negative seeds, got {self.seeds}")
        for name in (
            "envs_per_task",
            "horizon",
            "updates_per_step",
            "eval_episodes",
            "toy_tasks",
            "log_every",
            "n_step",
        ):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be >= 1, got {getattr(self, name)}")
        for name in ("warmup_steps", "eval_every", "checkpoint_every"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")
        if self.update_first and self.warmup_steps < 1 and self.learning_starts == "warmup":
            raise ValueError("update_first: needs warmup_steps >= 1 (its first update samples the replay "
                             "before that step's transitions are added)")  # fmt: skip
        if self.steps < self.envs_per_run:
            raise ValueError(
                f"steps: {self.steps} is less than one vector step ({self.envs_per_run} envs per run)"
            )
        if self.batch_size is not None and (self.batch_size < self.n_tasks or self.batch_size % self.n_tasks):
            raise ValueError(
                f"batch_size: {self.batch_size} is not a positive multiple of the {self.n_tasks} tasks"
            )
        if self.replay_capacity < self.n_tasks:
            raise ValueError(f"replay_capacity: {self.replay_capacity} is less than one slot per task")
        if not 0 < self.gamma < 1 or not 0 < self.tau <= 1:
            raise ValueError("gamma must be in (0, 1) and tau in (0, 1]")
        if self.init_temperature is not None and self.init_temperature <= 0:
            raise ValueError(f"init_temperature: must be > 0, got {self.init_temperature}")
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden: need positive widths, got {self.hidden}")
        if self.critic_hidden is not None and (not self.critic_hidden or min(self.critic_hidden) < 1):
            raise ValueError(f"critic_hidden: need positive widths, got {self.critic_hidden}")
        if self.replay_per_env is not None and self.replay_per_env < 1:
            raise ValueError(f"replay_per_env: must be >= 1, got {self.replay_per_env}")
        if self.n_step > 1 and self.replay_per_task < self.n_step * self.envs_per_task:
            raise ValueError(f"n_step: the replay holds fewer than {self.n_step} steps per env")
        if self.critic not in ("mse", "c51"):
            raise ValueError(f"critic: must be mse or c51, got {self.critic!r}")
        if self.num_atoms < 2:
            raise ValueError(f"num_atoms: C51 needs >= 2 atoms, got {self.num_atoms}")
        lo, hi = self.support
        if not lo < hi:
            raise ValueError(f"v_min: the support [{lo:g}, {hi:g}] is empty (v_min must be < v_max)")
        if not self.log_std_min < self.log_std_max:
            raise ValueError(
                f"log_std_min: must be < log_std_max, got [{self.log_std_min:g}, {self.log_std_max:g}]"
            )
        if not self.weight_decay >= 0:
            raise ValueError(f"weight_decay: must be >= 0, got {self.weight_decay}")
        if self.reward_norm is True and self.bounded:
            raise ValueError(
                "reward_norm: the bounded critic (sparse rewards) needs raw returns in [0, 1]; pass "
                "--reward-norm None (on unless bounded) or False, or --bounded-critic False"
            )
        if not self.time_limit >= 0:
            raise ValueError(f"time_limit: must be >= 0 seconds, got {self.time_limit}")
        if not 0 <= self.ez_epsilon <= 1:
            raise ValueError(f"ez_epsilon: must be in [0, 1], got {self.ez_epsilon}")
        if self.ez_mu <= 1:
            raise ValueError(f"ez_mu: must be > 1, got {self.ez_mu}")
        if not 1 <= self.levy_alpha < np.inf:  # the core takes alpha_offset = levy_alpha - 1 >= 0
            raise ValueError(
                f"levy_alpha: --levy-alpha, mt-levy-no-sr's Lomax tail shape, must be finite and >= 1, "
                f"got {self.levy_alpha}"
            )
        if self.physics == "mujoco" and self.device == "cuda":
            raise ValueError("physics: mujoco (C MuJoCo) runs on the CPU; --device cuda needs --physics warp")
        if self.devices is not None and self.devices < 1:
            raise ValueError(f"devices: must be >= 1, got {self.devices}")
        if self.replay_sampling == "shared" and self.n_step > 1:
            raise ValueError("replay_sampling: shared draws one-step rows; it cannot take n_step > 1")
        if self.replay_sampling == "shared":
            rows, first = self.batch_per_task * self.n_tasks, self.first_update_step
            stored = min(first + int(not self.update_first), self.vector_steps) * self.envs_per_run
            held = min(stored, self.replay_per_task * self.n_tasks)
            if held < rows:
                fix = "warmup_steps, " if self.learning_starts == "warmup" else ""
                raise ValueError(
                    f"replay_sampling: shared draws {rows} distinct rows, but the replay holds only {held} "
                    f"at the first update (vector step {first + 1}); raise {fix}replay_capacity or lower "
                    "batch_size"
                )
            if self.shard == "envs":
                raise ValueError("replay_sampling: shared needs shard=runs (a run's replay on one device)")
        if self.neighbors is not None:
            if self.env == "toy":
                raise ValueError("neighbors: not for env=toy (the toy env ranks tasks by goal direction)")
            if self.env == "mt50" and self.neighbors in ("paper", "minilm"):
                raise ValueError(
                    f"neighbors: {self.neighbors} covers MT10 only; MT50 takes care (the default) or a file"
                )
            if self.neighbors not in ("paper", "minilm", "care"):
                path = Path(self.neighbors)
                if path.suffix.lower() not in (".npy", ".json") or not path.is_file():
                    raise ValueError(
                        f"neighbors: expected paper, care, minilm or an existing .npy/.json embeddings file, "
                        f"got {self.neighbors!r}"
                    )

    def sac_config(self, obs_dim: int, act_dim: int) -> mhsac.SACConfig:
        from mtlevy.agents import mhsac

        sparse = self.reward == "sparse"
        return mhsac.SACConfig(
            n_tasks=self.n_tasks,
            obs_dim=obs_dim,
            act_dim=act_dim,
            hidden=tuple(self.hidden),
            critic_hidden=None if self.critic_hidden is None else tuple(self.critic_hidden),
            gamma=self.gamma,
            tau=self.tau,
            actor_lr=self.actor_lr,
            critic_lr=self.critic_lr,
            alpha_lr=self.alpha_lr,
            init_temperature=self.init_temperature
            or (SAC.init_temperature_sparse if sparse else SAC.init_temperature_dense),
            bounded_critic=self.bounded,
            log_std_min=self.log_std_min,
            log_std_max=self.log_std_max,
            log_std_bound=self.log_std_bound,
            batch_per_task=self.batch_per_task,
            matmul_precision=self.matmul_precision,
            obs_norm=self.obs_norm,
            n_step=self.n_step,
            weight_init=self.weight_init,
            tanh_logp=self.tanh_logp,
            replay_sampling=self.replay_sampling,
            actor_layer_norm=self.actor_layer_norm,
            critic_layer_norm=self.critic_layer_norm,
            weight_decay=self.weight_decay,
            critic=self.critic,
            num_atoms=self.num_atoms,
            v_min=self.support[0],
            v_max=self.support[1],
        )

    def method_kwargs(self) -> dict:
        """The exploration methods' settings (keyword arguments of :func:`exploration.make`)."""
        return dict(
            **task_neighbors(self),
            horizon=self.horizon,
            n_neighbors=min(EXPLORER["n_neighbors"], self.n_tasks),
            levy_alpha=self.levy_alpha,
            reset_counter=self.reset_counter,
            gate_every_step=self.gate_every_step,
            ez_epsilon=self.ez_epsilon,
            ez_mu=self.ez_mu,
            explorer_backend=self.explorer_backend,
        )

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["out"] = str(self.out)
        d["method"], d["seeds"], d["hidden"] = list(self.method), list(self.seeds), list(self.hidden)
        d["critic_hidden"] = None if self.critic_hidden is None else list(self.critic_hidden)
        return d

    @classmethod
    def from_json(cls, d: dict) -> TrainConfig:
        d = dict(d)
        d["out"] = Path(d["out"])
        d["method"], d["seeds"], d["hidden"] = tuple(d["method"]), tuple(d["seeds"]), tuple(d["hidden"])
        if d.get("critic_hidden") is not None:
            d["critic_hidden"] = tuple(d["critic_hidden"])
        d.setdefault("physics", "warp")  # a job saved before C MuJoCo physics existed ran on MuJoCo Warp
        return cls(**d)


# Every field whose type is a choice list (a Literal, from mtlevy.settings), with its choices: what
# validate checks a config read from a file against (tyro checks the flags as it parses them).
_CHOICES = {
    name: get_args(hint) for name, hint in get_type_hints(TrainConfig).items() if get_origin(hint) is Literal
}


def task_neighbors(cfg: TrainConfig) -> dict:
    """How MT-Lévy's explorers rank the job's tasks (``cfg.neighbors``): ``{"neighbors": ranking}`` or
    ``{"embeddings": matrix}``, keyword arguments of :class:`mtlevy.Explorer`."""
    if cfg.env == "toy":
        a = 2 * np.pi * np.arange(cfg.toy_tasks) / cfg.toy_tasks  # toy tasks: goal directions
        return {"embeddings": np.stack([np.cos(a), np.sin(a)], axis=1)}
    from mtlevy import task_metadata

    if cfg.env == "mt10" and cfg.neighbors in (None, "paper"):
        return {"neighbors": np.array(task_metadata.PAPER_NEIGHBORS)}
    # MT50's default: CARE's RoBERTa embeddings, the source of the paper's MT10 ranking
    source = "care" if cfg.neighbors is None else cfg.neighbors
    return {"embeddings": task_metadata.load_embeddings(source, task_metadata.BENCHMARKS[cfg.env])}


PAPER_MAIN_METHODS = ("mhsac", "ez-greedy", "qmp", "mt-levy")


def _paper_job(name: str, reward: str, method: tuple[str, ...]) -> TrainConfig:
    """One of the paper's jobs on one GPU: its methods x 3 seeds, 20 M env steps per run, in runs/NAME."""
    return TrainConfig(method=method, seeds=(0, 1, 2), reward=reward, device="cuda", out=Path("runs") / name)


# --preset scale's values (its MT50 variant changes a few).
SCALE = dict(
    device="cuda",
    envs_per_task=400,
    replay_per_env=1024,
    batch_size=32_000,
    updates_per_step=2,
    gamma=0.97,
    n_step=8,
    tau=0.1,
    critic="c51",
    num_atoms=101,
    reward_norm=None,
    hidden=(512, 256, 128),
    critic_hidden=(1024, 512, 256),
    actor_layer_norm=True,
    critic_layer_norm=True,
    weight_decay=0.001,
    init_temperature=0.001,
    alpha_lr=3e-4,
    log_std_min=-5.0,
    log_std_max=0.0,
    obs_norm="shared",
    stagger_starts=True,
    warmup_steps=10,
    eval_every=2_000_000,
    log_every=400_000,
    checkpoint_every=0,
    out=Path("runs/scale"),
)

PRESETS = {
    # The paper's experiment (Table I): the defaults.
    "paper": TrainConfig(),
    # The authors' code (lgw1226/mt-levy: conf/config.yaml, main.py, src/mt_levy/) where it differs from
    # the paper's text: 2 hidden layers of 400, Xavier-uniform weights, the epsilon tanh log-prob,
    # updates from the 1280th stored transition, 1280 rows drawn from all tasks' replay together, the
    # gate checked mid-bout, the counter never restarted, full float32 matmuls, QMP scored with the
    # proposer's critic, evaluation every 100k env steps, the initial temperature 0.1 with sparse rewards
    # too (docs/faithfulness.md: what stays different).
    "authors": TrainConfig(
        hidden=(400, 400),
        init_temperature=0.1,  # conf/config.yaml's one `init_temp`; `sparse` changes only the critic
        weight_init="xavier-uniform",
        tanh_logp="epsilon",
        learning_starts="batch",
        replay_sampling="shared",
        gate_every_step=True,
        reset_counter=False,
        matmul_precision="float32",
        qmp_score="proposer",
        eval_every=100_000,
        eval_episodes=10,
    ),
    # The README's main job (`./dev train`): MT-Lévy against multi-head SAC on MT10 on the CPU (C MuJoCo),
    # sized for 2 cores, where the learner costs ~4/5 of a vector step: an update at the paper's sizes
    # (3 x 400, batch 1280) costs ~0.5 s there, so the nets are 2 x 256 with 32 rows per task; 2 updates per
    # vector step of 4 envs per task, 3-step targets and gamma 0.97 (FastTD3's MT10 value) make the most of
    # the updates the CPU affords, with learning rate 1e-3 and a LayerNorm in the critics' trunk (FastSAC's).
    # The runs that chose these: docs/training.md, "The CPU job"; time and what it learns: README, Quick
    # start (260k env steps per run, ~14 min on an idle 2-core machine).
    "quick": TrainConfig(
        method=("mhsac", "mt-levy"),
        steps=260_000,
        envs_per_task=4,
        hidden=(256, 256),
        batch_size=320,
        updates_per_step=2,
        n_step=3,
        gamma=0.97,
        actor_lr=1e-3,
        critic_lr=1e-3,
        critic_layer_norm=True,
        warmup_steps=50,
        eval_every=40_000,
        eval_episodes=4,
        log_every=8_000,
        checkpoint_every=100_000,
        out=Path("out/train"),
    ),
    # Many envs per task on one GPU: FastTD3's MT10 recipe with FastSAC's SAC settings (where each
    # value comes from: docs/training.md, "Training at scale").
    "scale": TrainConfig(**SCALE),
    # MT50 at scale: the same, with FastTD3's MT50 changes (8,192 envs: 164 per task, gamma 0.99).
    "scale-mt50": TrainConfig(
        **dict(
            SCALE, env="mt50", envs_per_task=164, gamma=0.99, batch_size=32_800, out=Path("runs/scale-mt50")
        )
    ),  # fmt: skip
    # The paper's runs (docs/training.md), on one GPU, 3 seeds, 20 M env steps per run each:
    # the main comparison with dense and with sparse rewards, and the ablations (sparse), whose MT-Lévy
    # reference is paper-sparse's (`mtlevy compare runs/paper-sparse runs/paper-ablations`).
    "paper-dense": _paper_job("paper-dense", "dense", PAPER_MAIN_METHODS),
    "paper-sparse": _paper_job("paper-sparse", "sparse", PAPER_MAIN_METHODS),
    "paper-ablations": _paper_job(
        "paper-ablations", "sparse", ("mt-levy-no-sharing", "mt-levy-no-levy", "mt-levy-no-sr")
    ),
}
"""Starting points of ``mtlevy train --preset NAME`` (flags then change single fields)."""


# What ``--resume`` may change: the job's length (raised only), this process's time limit and how it
# reports; the rest is the saved job's.
RESUME_MAY_CHANGE = ("steps", "progress", "plot", "verbose", "time_limit")


def job_config(cfg: TrainConfig, given: set[str] | None = None) -> TrainConfig:
    """The config the job in ``cfg.out`` runs with; ValueError naming the field of anything that
    does not fit, before any set-up.

    A fresh job runs ``cfg`` (``out`` must not hold another job unless ``overwrite``); its replay
    capacity is recorded as used (capped at a run's total transitions). ``resume`` continues the saved
    job with its saved settings: only the fields of ``RESUME_MAY_CHANGE`` may differ (``steps`` only
    upwards). ``given``: the fields set on purpose (the CLI's flags); default: those that differ from
    ``TrainConfig()``'s defaults, and ``cfg``'s reporting fields and time limit.
    """
    cfg.validate()
    out = Path(cfg.out)
    check_out_dir(out, checkpoint_bytes(cfg))
    if not cfg.resume:
        if (out / CHECKPOINT).exists() and not cfg.overwrite:
            raise ValueError(
                f"out: {out} already holds a run ({CHECKPOINT}); pass --resume to continue it, "
                "--overwrite to start it afresh, or another --out"
            )
        return dataclasses.replace(cfg, replay_capacity=cfg.replay_per_task * cfg.n_tasks)
    if cfg.overwrite:
        raise ValueError(
            "overwrite: --resume continues the job in --out, --overwrite starts it afresh; pick one"
        )
    if not holds_job(out):
        raise ValueError(f"resume: {out} holds no run to resume ({CONFIG} and {CHECKPOINT})")
    try:
        saved = TrainConfig.from_json(json.loads((out / CONFIG).read_text()))
        saved.validate()
    except (ValueError, TypeError, KeyError) as e:
        raise ValueError(f"resume: {out / CONFIG} is not a job's config ({e})") from None
    read_meta(out / CHECKPOINT)  # a torn or corrupt file stops the job here, before any write
    defaults = TrainConfig()
    if given is None:
        given = {f.name for f in dataclasses.fields(cfg) if getattr(cfg, f.name) != getattr(defaults, f.name)}
        # how this process reports and how long it may train are its own, also where they equal the
        # defaults (a config that job_config already resolved keeps them)
        given |= set(RESUME_MAY_CHANGE[1:])
    ignore = {"resume", "overwrite", "out", *RESUME_MAY_CHANGE}
    for name in sorted(given - ignore):
        was, now = getattr(saved, name), getattr(cfg, name)
        if now != was:
            raise ValueError(
                f"{name}: the job in {out} was run with {was!r}, not {now!r}; "
                "--resume continues it with its saved settings (only --steps, to raise it, and "
                "--progress/--plot/--verbose may be given)"
            )
    steps = cfg.steps if "steps" in given else saved.steps
    if steps < saved.steps:
        raise ValueError(f"steps: the job in {out} runs {saved.steps} steps; --resume can only raise it")
    keep = {k: getattr(cfg, k) for k in RESUME_MAY_CHANGE[1:] if k in given}
    return dataclasses.replace(saved, steps=steps, out=out, resume=True, overwrite=False, **keep)


def checkpoint_bytes(cfg: TrainConfig) -> int:
    """About the size of the job's last checkpoint: every run's full replay (obs, next_obs, action,
    reward, done, ended; float32), which dwarfs the networks."""
    # Meta-World's sizes (the toy env pads its observation to the same size); imported here, so that
    # `--help` loads no gymnasium (mtlevy.envs registers its Gymnasium ids)
    from mtlevy.envs.types import ACT_DIM, OBS_DIM

    row = 2 * OBS_DIM + ACT_DIM + 3
    return len(cfg.method) * len(cfg.seeds) * cfg.n_tasks * cfg.replay_per_task * row * 4


def check_out_dir(out: Path, need: int) -> None:
    """ValueError unless ``out`` is a writable folder with room for a checkpoint, or can be made one
    (the job makes it when it starts). Creates nothing, so a check that fails leaves no trace."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {out} is a file, not a folder")
    base = out.absolute()
    while not base.exists() and base.parent != base:  # the nearest folder there is: out, or where it goes
        base = base.parent
    if not base.is_dir():
        raise ValueError(f"out: cannot write to {out} ({base} is a file, not a folder)")
    try:
        with tempfile.TemporaryFile(dir=base):  # unnamed on Linux (O_TMPFILE), gone when closed
            pass
    except OSError as e:
        raise ValueError(f"out: cannot write to {out} ({e.strerror or e})") from None
    free = shutil.disk_usage(base).free
    if free < need:
        raise ValueError(
            f"out: {out} has {free / 2**20:,.0f} MiB free, but the job's checkpoint needs about "
            f"{need / 2**20:,.0f} MiB (free some space, or pick another --out)"
        )
