"""Structured-config schemas of the two Hydra apps (``TrainConfig``, ``EvaluateConfig``), registered with
Hydra's ConfigStore.

``conf/train.yaml`` and ``conf/evaluate.yaml`` list ``train_schema`` / ``evaluate_schema`` first in their
defaults, so every group is typed by the dataclasses below: an unknown key or a wrong type fails before
any work starts, with Hydra's message naming the key. Range checks that types cannot express live in each
schema's ``validate()``, called by :func:`validate_train`.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from typing import Any

import torch
from hydra.core.config_store import ConfigStore

from sfw_rl.agent.config import AgentConfig
from sfw_rl.baselines import StallRuleConfig, default_oracle_grid
from sfw_rl.constants import STATIC_BEST_WEIGHTS
from sfw_rl.envs.config import EnvConfig, RewardConfig, WeightsConfig
from sfw_rl.planner.config import PlannerConfig
from sfw_rl.sim.config import SimConfig
from sfw_rl.worlds.config import EpisodeRef, ScenarioConfig


@dataclass
class TrainingEvalConfig:
    """Deterministic (mean-action) evaluation on held-out scenarios during training: the validation set
    (``scenario``, conf/scenario/validation.yaml), or the named ``episodes`` when listed."""

    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    episodes: list[EpisodeRef] = field(default_factory=list)  # non-empty: these named episodes instead
    runs: int = 2  # seeded runs per scenario (they differ by the scenario's randomisation)
    every_frames: int = 20_000
    max_agent_steps: int = 0  # cut evaluation episodes after this many agent steps (0: their time limit)
    baseline: bool = True  # also evaluate the static weights (weights.initial) once, for comparison
    # evaluate the untrained policy too (frame 0 of the learning curve): with ranges centred on good
    # weights it tells how much of the final score the starting point already had
    at_start: bool = True
    # torch threads while it runs; 0 = the training process's own (learner_threads). Same metrics whatever the
    # count. The collector workers wait during an evaluation, so on a quiet 2-core machine 2 threads take
    # ~11% less wall time (64 validation scenarios, compiled planner), but with one core busy elsewhere they
    # take 2.4x longer (each elementwise op waits for the thread that lost its core): 1 unless the machine is
    # known to be quiet (docs/benchmark-log.md, 2026-12-21 evening)
    threads: int = 0
    # run the periodic evaluations in a process of their own on a snapshot of the actor, so the learner never
    # waits for them (sfw_rl/runs/background_eval.py): same metrics, logged at the snapshot's frames a few
    # batches later; worth it where a core idles, as the collector's does at update-to-data ratio 1. Its
    # threads: evaluation.threads, else the training process's. The run waits for the final one there
    background: bool = False


@dataclass
class RecordConfig:
    mcap: bool = False  # write evaluated episodes to MCAP
    rrd: bool = False  # and/or straight to Rerun .rrd
    max_episodes: int = 12  # per evaluation


@dataclass
class TaskConfig:
    """The groups both apps share: what is simulated, how it is planned, and how the env scores it."""

    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    weights: WeightsConfig = field(default_factory=WeightsConfig)
    record: RecordConfig = field(default_factory=RecordConfig)

    def validate_task(self) -> None:
        """Range checks of the shared groups; raises ValueError with one line naming the field."""
        self.sim.validate()
        self.planner.validate()
        self.weights.validate()
        self.env.validate(self.sim.dt, self.planner.rate_hz)
        self.reward.validate()
        if self.record.max_episodes < 0:
            raise ValueError(f"record.max_episodes: must be >= 0, got {self.record.max_episodes}")


def validate_device(device: str, threads: dict[str, int]) -> None:
    """``device`` names a torch device this machine has; every thread count is >= 0 (0: torch's default)."""
    try:
        dev = torch.device(device)
    except RuntimeError:
        raise ValueError(f"device: {device!r} is not a torch device (cpu, cuda, cuda:1, ...)") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device: {device!r} asked for, but this torch sees no CUDA device")
    if dev.type not in ("cpu", "cuda"):
        raise ValueError(f"device: {device!r}: this project runs on cpu or cuda")
    for name, n in threads.items():
        if n < 0:
            raise ValueError(f"{name}: must be >= 0 (0: torch's default), got {n}")


def user_message(e: BaseException) -> str:
    """The one line an app prints for a refused input: a KeyError's message without the quotes ``str``
    adds, an OmegaConf error's first line (the rest repeats the key and the object type)."""
    text = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
    first = (str(text).splitlines() or [type(e).__name__])[0]
    key = getattr(e, "full_key", None)  # OmegaConf's errors carry the key the first line may not name
    return f"{key}: {first}" if key and key not in first else first


# what best_metric may select by: the in-training evaluation's success, collision rate and return (it logs
# more, runs.held_out.HELD_OUT_METRICS, but those can be NaN or better when lower)
EVAL_KEYS = ("eval/success", "eval/collision", "eval/return")


COLLECTOR_KINDS = ("single", "parallel_env", "multi_sync", "multi_async")
LOGGER_BACKENDS = ("csv", "tensorboard", "none")


@dataclass
class CollectorConfig:
    kind: str = "multi_sync"  # single | parallel_env | multi_sync | multi_async (conf/train.yaml picks the group)
    frames_per_batch: int = 256
    total_frames: int = 100_000
    workers: int = 2  # for parallel_env / multi_* kinds

    def validate(self) -> None:
        if self.kind not in COLLECTOR_KINDS:
            raise ValueError(f"collector.kind: expected one of {COLLECTOR_KINDS}, got {self.kind!r}")
        if self.frames_per_batch <= 0 or self.total_frames <= 0:
            raise ValueError("collector.frames_per_batch and collector.total_frames must be > 0")
        if self.kind != "single" and self.workers < 1:
            raise ValueError(f"collector.workers: collector.kind={self.kind} needs >= 1 worker, got {self.workers}")


@dataclass
class LoggerConfig:
    backend: str = "csv"  # csv | tensorboard | none
    # a tqdm bar (true), plain status lines (false), or null: a bar when stdout is a terminal, else lines
    progress: bool | None = None
    # without the bar (logs under nohup, CI): one plain status line every this many frames (0 = none)
    print_every_frames: int = 10_000

    def validate(self) -> None:
        if self.backend not in LOGGER_BACKENDS:
            raise ValueError(f"logger.backend: expected one of {LOGGER_BACKENDS}, got {self.backend!r}")


@dataclass
class TrainConfig(TaskConfig):
    name: str = "train"
    seed: int = 0
    device: str = "cpu"
    # torch intra-op threads of this process: the env's tensors are small, so extra threads cost more in
    # synchronisation than they give (and stall badly when the cores are shared); 0 = torch's default
    threads: int = 1
    # torch threads of the training process itself (learner, evaluation) when not ``threads``; 0 = ``threads``.
    # Collector workers keep ``threads``
    learner_threads: int = 0
    checkpoint_every_frames: int = 20_000
    resume: str | None = None  # a previous run folder to continue from
    # checkpoints/best.pt keeps the actor of the best in-training evaluation by this metric (a key the
    # evaluation logs), ties broken by the second; "" = no best.pt
    best_metric: str = "eval/success"
    best_tie_break: str = "eval/return"
    agent: AgentConfig = field(default_factory=AgentConfig)
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    evaluation: TrainingEvalConfig = field(default_factory=TrainingEvalConfig)


METHODS = ("planner", "dwa", "sfw", "sfw_sac", "static_best", "stall_rule", "oracle_static")
ORACLE = "oracle_static"


@dataclass
class EvaluateConfig(TaskConfig):
    name: str = "evaluate"
    seed: int = 0
    device: str = "cpu"
    threads: int = 1  # torch intra-op threads (see TrainConfig.threads); 0 = torch's default
    methods: list[str] = field(default_factory=lambda: ["planner"])
    checkpoint: str | None = None  # a training run folder or checkpoint file, for sfw_sac
    # or several (one per training seed): sfw_sac runs each as sfw_sac@<i>, and the report adds their mean
    # over seeds with a 95% interval
    checkpoints: list[str] = field(default_factory=list)
    runs: int = 1
    static_best: list[float] = field(default_factory=lambda: list(STATIC_BEST_WEIGHTS))  # sfw_rl/constants.py
    stall_rule: StallRuleConfig = field(default_factory=StallRuleConfig)  # sfw_rl/baselines.py
    # the weight sets oracle_static picks from (sfw_rl/baselines.py)
    oracle_grid: list[list[float]] = field(default_factory=default_oracle_grid)
    n_boot: int = 1000
    # a method to compare every other one with, run by run (sfw_sac@<i> for one of several seeds): the
    # report adds each method's paired difference to it (sfw_rl/results/paired.py)
    compare_to: str | None = None
    plots: bool = True
    suite_name: str = "custom"  # set by the suite group (e.g. suite=paper)
    plot_episodes: list[str] = field(default_factory=list)  # empty = the first four

    def policy_paths(self) -> list[str]:
        return ([self.checkpoint] if self.checkpoint else []) + list(self.checkpoints)

    def validate_compare_to(self) -> None:
        """``compare_to`` must name a method this evaluation runs, as the report will name it."""
        if self.compare_to is None:
            return
        base, at, k = self.compare_to.partition("@")
        n = len(self.policy_paths())
        if base not in self.methods:
            raise ValueError(f"compare_to: {self.compare_to!r} is not one of the evaluated methods "
                             f"({', '.join(self.methods)})")
        if base == "sfw_sac" and n > 1 and not (at and k.isdigit() and int(k) < n):
            raise ValueError(f"compare_to: sfw_sac runs once per checkpoint here; name one of sfw_sac@0 ... "
                             f"sfw_sac@{n - 1}")
        if at and not (base == "sfw_sac" and n > 1):
            raise ValueError(f"compare_to: {self.compare_to!r}: only sfw_sac with several checkpoints is run as "
                             "<method>@<i>")

    def validate(self) -> None:
        reject_unknown_keys(self)
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise ValueError(f"methods: unknown method {unknown[0]!r} (known: {', '.join(METHODS)})")
        if "sfw_sac" in self.methods and not self.policy_paths():
            raise ValueError("checkpoint: method sfw_sac needs checkpoint=<training run folder or .pt file> "
                             "(or checkpoints=[...])")
        if self.runs < 1:
            raise ValueError(f"runs: must be >= 1, got {self.runs}")
        if self.n_boot < 1:  # checked now, not after every episode has run
            raise ValueError(f"n_boot: must be >= 1, got {self.n_boot}")
        self.validate_compare_to()
        validate_device(self.device, {"threads": self.threads})
        if len(self.static_best) != 5 or any(w < 0 for w in self.static_best):
            raise ValueError(f"static_best: expected 5 weights >= 0, got {list(self.static_best)}")
        self.stall_rule.validate()
        if not self.oracle_grid or any(len(w) != 5 or min(w) < 0 for w in self.oracle_grid):
            raise ValueError("oracle_grid: expected a non-empty list of weight sets, 5 weights >= 0 each")
        self.validate_task()


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)
    cs.store(name="evaluate_schema", node=EvaluateConfig)


def reject_unknown_keys(cfg: Any, prefix: str = "") -> None:
    """A key the typed schema does not have. Hydra refuses ``agent.lr_actr=1e-3`` and suggests ``+agent.lr_actr``,
    which it then accepts; ``OmegaConf.to_object`` sets such a key as a plain attribute that nothing reads, so
    the run would ignore it without a word. Refused here instead, naming the closest known key."""
    if isinstance(cfg, (list, tuple)):
        for i, item in enumerate(cfg):
            reject_unknown_keys(item, f"{prefix[:-1]}[{i}].")
        return
    if not dataclasses.is_dataclass(cfg) or isinstance(cfg, type):
        return
    known = [f.name for f in dataclasses.fields(cfg)]
    for name, value in vars(cfg).items():
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1, cutoff=0.4)
            hint = f"; did you mean {prefix}{close[0]}?" if close else ""
            raise ValueError(f"{prefix}{name}: unknown key (the config's schema has no such setting, so nothing "
                             f"would read it){hint}")
        reject_unknown_keys(value, f"{prefix}{name}.")


def validate_train(cfg: TrainConfig) -> None:
    """Range checks of every group; raises ValueError with one line naming the field."""
    reject_unknown_keys(cfg)
    cfg.validate_task()
    cfg.agent.validate()
    cfg.collector.validate()
    if not cfg.agent.off_policy and cfg.collector.kind == "multi_async":
        raise ValueError(f"collector.kind: {cfg.agent.algorithm} learns on-policy and needs batches of its latest "
                         "policy (single, parallel_env or multi_sync), not multi_async")
    workers = cfg.collector.workers
    if cfg.collector.kind != "single" and cfg.env.batch_size % workers:  # each worker runs an equal share
        raise ValueError(f"env.batch_size: {cfg.env.batch_size} rows do not split evenly over collector.workers="
                         f"{workers} (each worker simulates batch_size / workers of them); use a multiple of "
                         f"{workers}, or collector=single")
    cfg.logger.validate()
    validate_device(cfg.device, {"threads": cfg.threads, "learner_threads": cfg.learner_threads})
    if cfg.evaluation.every_frames <= 0 or cfg.evaluation.max_agent_steps < 0:
        raise ValueError(f"evaluation.every_frames / evaluation.max_agent_steps: must be > 0 / >= 0, got "
                         f"{cfg.evaluation.every_frames} / {cfg.evaluation.max_agent_steps}")
    if cfg.checkpoint_every_frames <= 0:
        raise ValueError(f"checkpoint_every_frames: must be > 0, got {cfg.checkpoint_every_frames}")
    if cfg.evaluation.runs < 1:
        raise ValueError(f"evaluation.runs: must be >= 1, got {cfg.evaluation.runs}")
    if cfg.evaluation.threads < 0:
        raise ValueError(f"evaluation.threads: must be >= 0 (0: the training process's threads), got "
                         f"{cfg.evaluation.threads}")
    for name in ("best_metric", "best_tie_break"):
        key = getattr(cfg, name)
        if key and key not in EVAL_KEYS:  # a typo would silently never write best.pt
            raise ValueError(f"{name}: {key!r} is not an evaluation key (one of {', '.join(EVAL_KEYS)}, or \"\")")
