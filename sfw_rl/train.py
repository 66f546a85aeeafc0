"""Train an agent that sets the SFW planner's weights: ``python -m sfw_rl.train +experiment=sac_default``.

A batched ``SFWEnv`` in a TorchRL ``Collector`` (or a multi-process one) and the algorithm of
``agent.algorithm`` (``agent/algorithms.py``): SAC (default; the tensor-only update of ``agent/sac.py``,
twin critic as one ensemble, per-network gradient clipping, optionally compiled), TD3 (TorchRL ``TD3Loss``)
or PPO (TorchRL ``ClipPPOLoss`` + ``GAE``). Off-policy algorithms learn from a memory-mapped replay buffer
persisted incrementally (``agent/replay.py``) with optional n-step returns (TorchRL ``MultiStep``). The loop
follows TorchRL's own examples: collect a batch, learn from it (extend the buffer and do
``updates_per_batch`` gradient steps, or PPO's epochs over the batch), evaluate the mean policy on held-out
scenarios every ``evaluation.every_frames`` frames (keeping ``best.pt`` by that evaluation; in this process,
or with ``evaluation.background`` in a worker process of its own, ``runs/background_eval.py``), checkpoint."""

from __future__ import annotations

import copy
import functools
import json
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path

import hydra
import torch
import yaml
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from torchrl.collectors import Collector, MultiAsyncCollector, MultiSyncCollector
from torchrl.data.postprocs import MultiStep
from torchrl.envs import EnvBase, ParallelEnv
from torchrl.weight_update import SharedMemWeightSyncScheme
from tqdm import tqdm

from sfw_rl.agent.algorithms import make_algorithm
from sfw_rl.agent.replay import MemmapReplay, ReplayBufferError
from sfw_rl.config import TrainConfig, register, user_message, validate_train
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.results.metrics import json_safe
from sfw_rl.runs.background_eval import BackgroundEvaluator, EvalTask
from sfw_rl.runs.checkpoint import (
    BEST,
    LATEST,
    CheckpointError,
    load_checkpoint,
    resolve_checkpoint,
    save_checkpoint,
)
from sfw_rl.runs.held_out import (
    BASELINE,
    EVAL,
    actor_policy,
    baseline_policy,
    eval_parts,
    held_out,
)
from sfw_rl.runs.logging_utils import echo_stdout_to, make_logger, warn
from sfw_rl.runs.run_folder import discard_run_dir, refuse_overwrite
from sfw_rl.runs.workers import available_cores, start_worker_server, use_worker_start_method
from sfw_rl.sim.path import PathError
from sfw_rl.sim.simulator import check_world_scenarios_reachable
from sfw_rl.sim.world import world_file_key
from sfw_rl.worlds.config import EpisodeRef, ScenarioConfig
from sfw_rl.worlds.generator import resolve_scenarios

register()

def make_env(parts: EnvParts, device: str = "cpu", threads: int = 0) -> SFWEnv:
    """Module-level env factory: picklable, so collector and ParallelEnv workers can call it."""
    if threads > 0:
        torch.set_num_threads(threads)
    return SFWEnv(parts, device=device)


def train_parts(cfg: TrainConfig, processes: int = 1, notes: list[str] | None = None) -> EnvParts:
    """The training env's parts; ``processes``: how many may generate a scenario set not on disk yet;
    ``notes`` receives what is off with a generated set (:func:`sfw_rl.worlds.resolve_scenarios`)."""
    groups = resolve_scenarios(cfg.scenario, cfg.sim.robot.radius, processes=processes, notes=notes)
    if len(groups) != 1:
        raise ValueError(f"scenario: training draws from one world, this set spans {len(groups)} "
                         f"({', '.join(w.name for w, _ in groups)})")
    world, scenarios = groups[0]
    return EnvParts(world=world, scenarios=scenarios, sim=cfg.sim, planner=cfg.planner, env=cfg.env,
                    reward=cfg.reward, weights=cfg.weights, seed=cfg.seed)


def learner_threads(cfg: TrainConfig) -> int:
    """Torch threads of the training process (learner, evaluations): ``learner_threads``, else ``threads``;
    0 = torch's default."""
    return cfg.learner_threads or cfg.threads


def make_collector(cfg: TrainConfig, parts: EnvParts, policy, total_frames: int):
    kind = cfg.collector.kind
    if kind != "single":
        use_worker_start_method()  # workers fork from the project's fork server (sfw_rl/runs/workers.py)
    # whole batches: a collector collects its last batch in full anyway, and says so in a warning at every start
    # when the total is not a multiple of the batch (sac_default's 80,000 frames are 313 batches of 256)
    batch = cfg.collector.frames_per_batch
    # auto_register_policy_transforms=False: the policy is not recurrent, so the env needs no InitTracker or
    # primer; said explicitly, TorchRL 0.15 no longer warns that 0.16 will append them by default
    common = dict(frames_per_batch=batch, total_frames=-(-total_frames // batch) * batch, device=cfg.device,
                  auto_register_policy_transforms=False)
    if kind == "single":
        return Collector(make_env(parts, cfg.device), policy, **common)
    if kind == "parallel_env":
        n = cfg.collector.workers
        sub = replace(parts, env=replace(parts.env, batch_size=max(1, parts.env.batch_size // n)))
        fns = [functools.partial(make_env, replace(sub, seed=parts.seed + 101 * i), cfg.device, cfg.threads)
               for i in range(n)]
        return Collector(ParallelEnv(n, fns), policy, **common)
    n = cfg.collector.workers
    sub = replace(parts, env=replace(parts.env, batch_size=max(1, parts.env.batch_size // n)))
    fns = [functools.partial(make_env, replace(sub, seed=parts.seed + 101 * i), cfg.device, cfg.threads)
           for i in range(n)]
    cls = MultiSyncCollector if kind == "multi_sync" else MultiAsyncCollector
    # num_threads: TorchRL's multi collectors otherwise cut this process's torch threads to (its threads -
    # workers), at least 1, which silently undid learner_threads
    if learner_threads(cfg) > 0:
        common["num_threads"] = learner_threads(cfg)
    # atomic: each worker keeps its own copy of the weights (and of the exploration probability buffer)
    # and takes the learner's new version between two policy calls, at update_policy_weights_(); without
    # it a worker reads the weights in place while the optimiser writes them
    return cls(fns, policy, weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)}, **common)


# the settings a run's meaning depends on: a resume that changes any of them is named (``Trainer`` resume), except
# those that change only how it executes (the same numbers up to float rounding: README, docs/benchmark-log.md)
RUN_SECTIONS = ("scenario", "evaluation", "reward", "weights", "agent", "env", "planner", "sim", "collector")
EXECUTION_ONLY = frozenset({"device", "threads", "background", "compile", "group_rows"})
# what the static baseline's evaluation depends on: a resume that changes none of it keeps the checkpoint's
# baseline instead of evaluating the same weights on the same episodes again
BASELINE_SECTIONS = ("evaluation", "reward", "weights", "env", "planner", "sim")
# settings that change the networks' shapes: what a model mismatch most likely comes from
MODEL_SHAPE = {"agent.hidden", "agent.algorithm", "env.observe_motion", "env.people_observed"}


def config_differences(stored_yaml: str, current_yaml: str, sections: tuple[str, ...], most: int = 4,
                       skip: frozenset[str] = frozenset()) -> list[str]:
    """``key: <stored> in the checkpoint, <current> now`` for the first ``most`` leaf settings under ``sections``
    that differ between a checkpoint's config and this run's: what a refused resume should name. With ``skip``
    (last key names), such keys and keys one of the two configs lacks (a setting added since) are left out."""
    def leaves(node: object, prefix: str) -> dict[str, object]:
        if isinstance(node, dict):
            return {k: v for key, sub in node.items() for k, v in leaves(sub, f"{prefix}.{key}").items()}
        return {prefix: node}

    try:
        old, new = yaml.safe_load(stored_yaml) or {}, yaml.safe_load(current_yaml) or {}
    except yaml.YAMLError:
        return []
    differ = []
    for section in sections:
        a, b = leaves(old.get(section, {}), section), leaves(new.get(section, {}), section)
        keys = (a.keys() & b.keys()) - {k for k in a if k.rsplit(".", 1)[-1] in skip} if skip else a.keys() | b.keys()
        differ += [(k, a.get(k), b.get(k)) for k in sorted(keys) if a.get(k) != b.get(k)]
    differ.sort(key=lambda d: d[0] not in MODEL_SHAPE)  # what makes the networks' shapes differ first (stable)
    out = [f"{k}: {x} in the checkpoint, {y} now" for k, x, y in differ[:most]]
    return out + ([f"and {len(differ) - most} more"] if len(differ) > most else [])


def to_transitions(batch, gamma: float, multistep: MultiStep | None) -> dict[str, torch.Tensor]:
    """The learner's flat fields (:data:`sfw_rl.agent.sac.BATCH_KEYS`) of a collected batch [*rows, time].

    With ``multistep`` (TorchRL ``MultiStep``, ``agent.n_steps`` > 1) the rewards are first summed over up
    to n steps within the batch, stopping at an episode's end; ``discount`` is then gamma**steps and the
    bootstrap flag is the one of the step bootstrapped from (``MultiStep`` leaves ``terminated`` as is)."""
    terminated = batch.get(("next", "terminated")).reshape(batch.shape)
    if multistep is not None:
        batch = multistep(batch)
        steps = batch.get("steps_to_next_obs").reshape(batch.shape)  # 1..n
        t = torch.arange(steps.shape[-1], device=steps.device).expand_as(steps)
        terminated = terminated.gather(-1, t + steps - 1)
        discount = gamma ** steps.to(torch.float32)
    else:
        discount = torch.full(batch.shape, gamma)
    n = batch.numel()
    return {"observation": batch.get("observation").reshape(n, -1),
            "action": batch.get("action").reshape(n, -1),
            "reward": batch.get(("next", "reward")).reshape(n).to(torch.float32),
            "next_observation": batch.get(("next", "observation")).reshape(n, -1),
            "terminated": terminated.reshape(n).bool(),
            "discount": discount.reshape(n).to(torch.float32)}


class StopFlag:
    """SIGINT/SIGTERM set a flag; the loop checkpoints and exits at the end of the current batch."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}

    def _handle(self, signum: int, frame) -> None:
        if self.signum is not None:  # a second signal: give up at once
            raise KeyboardInterrupt
        self.signum = signum

    def restore(self) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)


class Trainer:
    def __init__(self, cfg: TrainConfig, run_dir: Path, scenario_processes: int | None = None):
        """``scenario_processes``: processes that may generate a training set not on disk yet; by default
        every core (nothing else runs this early in a training), 1 where no worker processes can start."""
        self.cfg = cfg
        self.run_dir = run_dir
        self.log_path = run_dir / "train.log"  # what the run printed (stdout, its warnings and a stop)
        # training time: this process's segment from its loop's start, the earlier segments' from the checkpoint
        self.segment_start: float | None = None
        self.wall_before = 0.0
        self.saved_at = -1  # frames of the last checkpoint written (the final one may rewrite it: one line)
        if learner_threads(cfg) > 0:
            torch.set_num_threads(learner_threads(cfg))
        torch.manual_seed(cfg.seed)
        notes: list[str] = []
        self.parts = train_parts(cfg, available_cores() if scenario_processes is None else scenario_processes,
                                 notes)
        for line in notes:  # e.g. doors too narrow for the generator: training never crosses them
            warn(f"train: warning: {line} (python -m sfw_rl.worlds check)", self.log_path)
        # the held-out sets before the run folder gets more than train.log's warnings (a log is disposable): a bad
        # one leaves no half run
        self.eval_sets = eval_parts(cfg)
        for parts in [self.parts, *(p for p, _ in self.eval_sets)]:
            check_world_scenarios_reachable(parts.world, parts.scenarios, cfg.sim)
        probe: EnvBase = make_env(self.parts, cfg.device)
        self.obs_size = probe.obs_size
        self.action_spec = probe.action_spec
        del probe
        self.algo = make_algorithm(cfg.agent, self.obs_size, self.action_spec, cfg.device)
        self.actor = self.algo.actor
        self.policy = self.algo.policy
        self.multistep = MultiStep(cfg.agent.gamma, cfg.agent.n_steps) if cfg.agent.n_steps > 1 else None
        # off-policy algorithms only; undo rows: what the run can write between two checkpoints (one interval
        # plus one batch)
        self.buffer = MemmapReplay(cfg.agent.buffer_size, run_dir / "checkpoints" / "buffer",
                                   undo_rows=cfg.checkpoint_every_frames + cfg.collector.frames_per_batch) \
            if self.algo.off_policy else None
        self.frames = 0
        self.updates = 0
        self.best: list[float] | None = None  # (metric, tie-break) of best.pt
        self.logger = make_logger(cfg.logger, run_dir)
        self.history: list[dict] = []
        self.baseline_metrics: dict[str, float] = {}
        # evaluation.background: the worker process while run() runs, and the evaluations a checkpoint left
        # in flight, to submit again
        self.background: BackgroundEvaluator | None = None
        self.unfinished: list[EvalTask] = []
        self.finishing = False  # resumed after all its frames, its final evaluation not done (restore)

    # -------------------------------------------------------------- pieces

    def transitions(self, batch) -> dict[str, torch.Tensor]:
        return to_transitions(batch, self.cfg.agent.gamma, self.multistep)

    def update(self) -> torch.Tensor:
        """One off-policy update on a sampled batch; the detached losses (``algo.loss_names``)."""
        out = self.algo.update(self.buffer.sample(self.cfg.agent.batch_size, self.cfg.device))
        self.updates += 1
        return out

    def learn(self, batch, sync_weights) -> dict[str, float]:
        """What the algorithm learns from one collected batch, and when the collectors get the new weights.

        Off-policy: the batch joins the replay buffer, the workers are synced, then ``updates_per_batch``
        updates follow (after warm-up; they overlap the workers' next batch). On-policy: the algorithm
        learns from the batch itself, then the workers are synced, so the next batch is the new policy's."""
        cfg = self.cfg.agent
        if not self.algo.off_policy:
            before = self.algo.updates
            logs = self.algo.learn(batch)
            self.updates += self.algo.updates - before
            sync_weights()
            return logs
        self.buffer.extend(self.transitions(batch.cpu()))
        sync_weights()
        if self.frames < cfg.warmup_frames or len(self.buffer) < cfg.batch_size:
            return {}
        for _ in range(cfg.updates_per_batch):
            losses = self.update()
        return dict(zip(self.algo.loss_names, losses.tolist(), strict=True))

    def evaluate(self) -> dict[str, float]:
        """The actor on the held-out set now, in this process (``runs.held_out.held_out``)."""
        return held_out(self.cfg, self.eval_sets, actor_policy(self.actor), EVAL, self.frames, self.run_dir)

    def baseline(self) -> dict[str, float]:
        """The static weights on the held-out set now, in this process."""
        return held_out(self.cfg, self.eval_sets, baseline_policy(self.cfg), BASELINE, self.frames, self.run_dir)

    def state(self) -> dict:
        return {"algorithm": self.cfg.agent.algorithm, "agent": self.algo.state_dict(),
                "actor": self.actor.state_dict(), "frames": self.frames, "updates": self.updates,
                "history": json.dumps(self.history), "best": json.dumps(self.best), "torch_rng": torch.get_rng_state(),
                "pending_evaluations": [t.to_state() for t in self.in_flight()], "wall_s": self.wall_s(),
                "baseline": json.dumps(self.baseline_metrics),
                **({"cuda_rng": torch.cuda.get_rng_state()} if str(self.cfg.device).startswith("cuda") else {})}

    def wall_s(self) -> float:
        """Seconds this run has trained, over all its segments (a resumed run adds the earlier ones)."""
        now = 0.0 if self.segment_start is None else time.perf_counter() - self.segment_start
        return self.wall_before + now

    def save(self) -> Path:
        """The replay buffer's files synced and its undo rows written first, then the checkpoint that
        names them (atomic rename), then the previous undo rows dropped: a kill at any moment leaves a
        checkpoint whose buffer state can be rebuilt exactly. Cost: one interval's rows, not the buffer."""
        folder = self.run_dir / "checkpoints"
        folder.mkdir(parents=True, exist_ok=True)
        state, held = self.state(), ""
        if self.buffer is not None:
            meta = self.buffer.save(str(self.frames))
            state |= {"buffer": meta, "buffer_size": len(self.buffer)}
            held = f" ({len(self.buffer)} transitions)"
        path = save_checkpoint(folder, state, self.config_yaml(), self.frames)
        if self.buffer is not None:
            self.buffer.drop_old_undo(meta["undo"])
        if self.frames != self.saved_at:  # the final save after a periodic one at the same frames: said once
            tqdm.write(f"checkpoint at {self.frames} frames{held}: {path}")
        self.saved_at = self.frames
        return path

    def config_yaml(self) -> str:
        return OmegaConf.to_yaml(OmegaConf.structured(self.cfg))

    def consider_best(self, metrics: dict[str, float], frames: int | None = None,
                      actor_state: dict[str, torch.Tensor] | None = None) -> bool:
        """Write ``best.pt`` (the actor, as ``load_policy`` reads it) when this evaluation beats the best so
        far by ``best_metric``, ties broken by ``best_tie_break``; off when ``best_metric`` is empty.
        ``frames`` / ``actor_state``: the snapshot a background evaluation scored (default: now's actor)."""
        cfg = self.cfg
        if not cfg.best_metric or cfg.best_metric not in metrics:
            return False
        score = [float(metrics[cfg.best_metric]), float(metrics.get(cfg.best_tie_break, 0.0))]
        if self.best is not None and score <= self.best:
            return False
        self.best = score
        frames = self.frames if frames is None else frames
        actor_state = self.actor.state_dict() if actor_state is None else actor_state
        save_checkpoint(self.run_dir / "checkpoints", {"actor": actor_state, "frames": frames,
                                                       "metrics": json.dumps(metrics)},
                        self.config_yaml(), frames, name=BEST)
        tqdm.write(f"best so far at {frames} frames: {cfg.best_metric}={score[0]:.3f}, "
                   f"{cfg.best_tie_break}={score[1]:.3f}")
        return True

    def restore(self, run: Path) -> None:
        folder = resolve_checkpoint(run)
        state = load_checkpoint(folder)
        trained = int(state["frames"]) >= self.cfg.collector.total_frames
        # a run stopped during its last batch checkpoints at total_frames with its final evaluation (and maybe
        # background ones) not done and no summary.json: resuming it finishes it instead of "nothing to do"
        run_folder = (folder if folder.is_dir() else folder.parent).parent
        self.finishing = trained and (bool(state.get("pending_evaluations"))
                                      or not (run_folder / "summary.json").exists())
        algorithm = state.get("algorithm", "sac")
        if algorithm != self.cfg.agent.algorithm:
            raise CheckpointError(f"{state['_path']}: trained with agent.algorithm={algorithm}, this run is "
                                  f"{self.cfg.agent.algorithm}")
        try:
            self.algo.load_state_dict(state["agent"])
            if self.buffer is not None and (not trained or self.finishing):
                self.buffer.restore(folder / "buffer", state["buffer"])  # (a finished run copies no buffer)
        except ReplayBufferError as e:
            raise CheckpointError(str(e)) from None
        except (KeyError, RuntimeError, ValueError, FileNotFoundError) as e:
            differ = config_differences(state.get("_config", ""), self.config_yaml(), ("agent", "env"))
            why = (f"these settings differ from the checkpoint's: {'; '.join(differ)} (resume with the run's own "
                   "experiment and overrides)" if differ else f"{type(e).__name__}: {str(e).splitlines()[0][:160]}")
            raise CheckpointError(f"{state['_path']}: does not match this model/config ({why})") from None
        self.frames, self.updates = int(state["frames"]), int(state["updates"])
        self.wall_before = float(state.get("wall_s", 0.0))  # (0 in checkpoints written before it was kept)
        self.history = json.loads(state["history"])
        self.best = json.loads(state.get("best", "null"))
        self.unfinished = [EvalTask.from_state(t) for t in state.get("pending_evaluations", [])]
        baseline = json.loads(state.get("baseline", "{}"))
        if baseline and not config_differences(state.get("_config", ""), self.config_yaml(), BASELINE_SECTIONS,
                                               most=1, skip=EXECUTION_ONLY):
            self.baseline_metrics = baseline  # the same weights on the same episodes: not evaluated again
        torch.set_rng_state(state["torch_rng"])
        if "cuda_rng" in state and torch.cuda.is_available():
            torch.cuda.set_rng_state(state["cuda_rng"])
        if trained and not self.finishing:
            return
        changed = config_differences(state.get("_config", ""), self.config_yaml(), RUN_SECTIONS, most=6,
                                     skip=EXECUTION_ONLY)
        if changed:  # the networks fit, but the run would go on under other settings than it started with
            warn(f"train: warning: resuming {state['_path']} with settings that differ from the run's: "
                 f"{'; '.join(changed)}. The run goes on with this command's; to continue it as it was, resume "
                 "with the run's own experiment and overrides", self.log_path)
        if self.buffer is not None and len(self.buffer) != int(state["buffer_size"]):
            raise CheckpointError(f"{folder / 'buffer'}: holds {len(self.buffer)} transitions, the checkpoint "
                                  f"expects {state['buffer_size']}")
        self.algo.set_frames(self.frames)
        held = f", {len(self.buffer)} transitions in the buffer" if self.buffer is not None else ""
        print(f"resumed from {state['_path']}: {self.frames} frames{held}")

    # -------------------------------------------------------------- loop

    def snapshot(self, prefix: str, for_best: bool) -> EvalTask:
        """An evaluation of the actor as it is now, to run later (its weights copied)."""
        return EvalTask(prefix, self.frames, {k: v.detach().clone() for k, v in self.actor.state_dict().items()},
                        for_best)

    def in_flight(self) -> list[EvalTask]:
        """Evaluations submitted but not yet recorded, oldest first: what a checkpoint keeps."""
        return self.unfinished + (self.background.pending if self.background is not None else [])

    def run_now(self, task: EvalTask) -> dict[str, float]:
        """``task`` in this process (an evaluation a checkpoint left in flight, or a start evaluation)."""
        if task.actor_state is None:
            policy = baseline_policy(self.cfg)
        else:
            actor = copy.deepcopy(self.actor)
            actor.load_state_dict(task.actor_state)
            policy = actor_policy(actor)
        return held_out(self.cfg, self.eval_sets, policy, task.prefix, task.frames, self.run_dir)

    def record(self, task: EvalTask, metrics: dict[str, float], background: bool) -> None:
        """A finished evaluation: logged at its snapshot's frames, kept (the baseline for the summary, an
        actor's in the history, in frame order), and weighed for ``best.pt`` when it competes."""
        self.logger.log(metrics, task.frames)
        if task.prefix == BASELINE:
            self.baseline_metrics = metrics
        else:
            at = len(self.history)
            while at > 0 and self.history[at - 1]["frames"] > task.frames:
                at -= 1
            self.history.insert(at, {"frames": task.frames, **metrics})
        if background:
            tqdm.write(f"{task.prefix} at {task.frames} frames (background): success="
                       f"{metrics[f'{task.prefix}/success']:.3f}, return={metrics[f'{task.prefix}/return']:.1f}")
        if task.for_best:
            self.consider_best(metrics, task.frames, task.actor_state)

    def collect_background(self, wait: bool = False) -> dict[str, float]:
        """Record the background evaluations finished so far (every one submitted, with ``wait``); the
        metrics of the latest actor evaluation among them ({} if none)."""
        latest: dict[str, float] = {}
        if self.background is None:
            return latest
        for task, metrics in (self.background.wait() if wait else self.background.poll()):
            self.record(task, metrics, background=True)
            if task.prefix == EVAL:
                latest = metrics
        return latest

    def start_evaluations(self) -> None:
        """Before the loop: the evaluations a checkpoint left in flight, the static weights on the held-out
        set (``evaluation.baseline``; a resume keeps the checkpoint's when :data:`BASELINE_SECTIONS` are
        unchanged) and, for a new run, the untrained actor as frame 0 of the learning curve
        (``evaluation.at_start``); submitted to the background evaluator when there is one."""
        cfg = self.cfg.evaluation
        tasks, self.unfinished = self.unfinished, []
        if cfg.baseline and not self.baseline_metrics and not any(t.prefix == BASELINE for t in tasks):
            tasks.append(EvalTask(BASELINE, self.frames))
        if cfg.at_start and self.frames == 0:
            tasks.append(self.snapshot(EVAL, for_best=False))
        for task in tasks:
            if self.background is not None:
                self.background.submit(task)
            else:
                self.record(task, self.run_now(task), background=False)

    def run(self) -> dict:
        cfg = self.cfg
        if cfg.resume:
            self.restore(Path(cfg.resume))
        remaining = cfg.collector.total_frames - self.frames
        if remaining <= 0 and not self.finishing:
            print(f"nothing to do: {self.frames} frames already trained")
            return {}
        if remaining <= 0:
            print(f"finishing: {self.frames} frames already trained; the final evaluation and summary are still to do")
            remaining = 0
        if cfg.resume:  # a run killed after its checkpoint logged steps (and evaluations) it will do again
            self.logger.forget_after(self.frames, [(t.prefix, t.frames) for t in self.unfinished])
        if cfg.collector.kind != "single" or cfg.evaluation.background:
            start_worker_server()  # its imports run beside the evaluations before the loop
        if cfg.evaluation.background:
            spec = self.action_spec.space
            self.background = BackgroundEvaluator(cfg, self.run_dir, self.obs_size, spec.low, spec.high)
        try:
            return self.train(remaining)
        finally:
            if self.background is not None:
                self.background.close(kill=bool(self.background.pending))
                self.background = None

    def train(self, remaining: int) -> dict:
        """The loop of :meth:`run`: collect, learn, evaluate, checkpoint; then the final evaluation (only
        that, for a run resumed after all its frames: ``remaining`` 0)."""
        self.start_evaluations()
        start, last_eval = time.perf_counter(), {}
        self.segment_start = start
        evaluated_at = -1  # frames of the latest periodic evaluation (the final one reuses it when they match)
        if remaining > 0:
            last_eval, evaluated_at = self.loop(remaining, start)
        return self.finish(start, last_eval, evaluated_at)

    def loop(self, remaining: int, start: float) -> tuple[dict, int]:
        """Collect ``remaining`` frames, learning, evaluating and checkpointing as they come; a stop signal
        checkpoints and exits. Returns the latest evaluation's metrics and its frames (-1: none)."""
        cfg = self.cfg
        collector = make_collector(cfg, self.parts, self.policy, remaining)
        evals, ckpts = Every(cfg.evaluation.every_frames, self.frames), Every(cfg.checkpoint_every_frames, self.frames)
        progress = Progress(cfg, self.frames)
        recent = RecentSuccess()
        last_eval: dict = {}
        evaluated_at = -1
        stop = StopFlag()
        try:
            for batch in collector:
                self.frames += batch.numel()
                self.algo.set_frames(self.frames)
                logs = self.learn(batch, collector.update_policy_weights_)
                recent.add(batch)
                logs.update(self.train_stats(batch, recent, time.perf_counter() - start))
                if evals.due(self.frames):
                    evaluated_at = self.frames
                    if self.background is not None:
                        self.background.submit(self.snapshot(EVAL, for_best=True))
                    else:
                        last_eval = self.evaluate()
                        logs.update(last_eval)
                        self.consider_best(last_eval)
                last_eval = self.collect_background() or last_eval
                self.logger.log(logs, self.frames)
                self.history.append({"frames": self.frames, **logs})
                progress.update(self.frames, batch.numel(), logs, last_eval)
                if ckpts.due(self.frames):
                    self.save()
                if stop.signum is not None:
                    break
        finally:
            progress.close()
            collector.shutdown()  # TorchRL's shutdown hands this process threads of its own choosing
            if learner_threads(cfg) > 0:
                torch.set_num_threads(learner_threads(cfg))
            stop.restore()
        if stop.signum is not None:
            ckpt = self.save()
            name = signal.Signals(stop.signum).name
            warn(f"{name}: stopped at {self.frames} frames; checkpoint {ckpt}; resume with resume={self.run_dir}",
                 self.log_path)
            sys.exit(128 + stop.signum)
        return last_eval, evaluated_at

    def finish(self, start: float, last_eval: dict, evaluated_at: int) -> dict:
        """The final evaluation, checkpoint and summary.json."""
        # the final evaluation: the periodic one when the last batch ended on an evaluation period (the same
        # weights and episodes, so the same metrics), else a new one
        if self.background is not None:  # the worker has compiled its planner already: the final one there too
            if evaluated_at != self.frames:
                self.background.submit(self.snapshot(EVAL, for_best=True))
            # tasks finish in order, so the latest actor evaluation is the one at these frames (done already
            # in the last batch's poll, or now)
            final = self.collect_background(wait=True) or last_eval
        elif evaluated_at == self.frames:
            final = last_eval
        else:
            final = self.evaluate()
            self.consider_best(final)
            self.logger.log(final, self.frames)
            self.history.append({"frames": self.frames, **final})
        ckpt = self.save()
        segment = time.perf_counter() - start
        summary = {"frames": self.frames, "updates": self.updates, "checkpoint": str(ckpt),
                   "logs": str(self.logger.path), "wall_s": self.wall_before + segment, "segment_wall_s": segment,
                   **self.baseline_metrics,
                   **final}
        (self.run_dir / "summary.json").write_text(json.dumps(json_safe(summary), indent=2))
        return summary

    def train_stats(self, batch, recent: RecentSuccess, elapsed: float) -> dict[str, float]:
        """What the training loop logs for each batch besides the losses."""
        stats = {"train/reward": batch.get(("next", "reward")).mean().item(),
                 "train/fps": self.frames / max(elapsed, 1e-9), "train/elapsed_s": elapsed,
                 "train/random_prob": self.algo.exploration, "train/updates": self.updates}
        if recent.values:
            stats["train/success"] = recent.mean()
        return stats


class Every:
    """Due once each time the frame count reaches the next multiple of ``period`` after ``frames``."""

    def __init__(self, period: int, frames: int):
        self.period = period
        self.next = (frames // period + 1) * period if period > 0 else None

    def due(self, frames: int) -> bool:
        if self.next is None or frames < self.next:
            return False
        self.next += self.period
        return True


class RecentSuccess:
    """Success of the last ``n`` training episodes that ended (the collectors' auto-reset episodes)."""

    def __init__(self, n: int = 100):
        self.n = n
        self.values: list[float] = []

    def add(self, batch) -> None:
        done = batch.get(("next", "done")).squeeze(-1)  # [*rows, time]
        if done.any():
            self.values = (self.values + batch.get(("next", "info", "success"))[done].squeeze(-1).tolist())[-self.n:]

    def mean(self) -> float:
        return sum(self.values) / len(self.values)


class Progress:
    """A tqdm bar for a terminal, or one plain status line every ``logger.print_every_frames`` frames
    for a log file (``logger.progress``: true / false, or null to decide by whether stdout is a terminal),
    so a redirected log holds lines, not bar redraws joined by carriage returns."""

    def __init__(self, cfg: TrainConfig, frames: int):
        self.total = cfg.collector.total_frames
        bar = cfg.logger.progress if cfg.logger.progress is not None else sys.stdout.isatty()
        self.bar = tqdm(total=self.total, initial=frames, disable=not bar, unit="frame", dynamic_ncols=True,
                        file=sys.stdout)
        every = cfg.logger.print_every_frames
        self.lines = Every(every, frames) if every > 0 and not bar else None

    def update(self, frames: int, n: int, logs: dict[str, float], last_eval: dict[str, float]) -> None:
        self.bar.update(n)
        self.bar.set_postfix(fps=f"{logs.get('train/fps', 0):.0f}", success=f"{logs.get('train/success', 0):.2f}",
                             eval=f"{last_eval.get('eval/success', float('nan')):.2f}")
        if self.lines is not None and self.lines.due(frames):
            print(status_line(frames, self.total, logs, last_eval), flush=True)

    def close(self) -> None:
        self.bar.close()


def status_line(frames: int, total: int, logs: dict[str, float], last_eval: dict[str, float]) -> str:
    """One plain progress line (for logs without a progress bar)."""
    parts = [f"frames {frames}/{total}", f"{logs.get('train/fps', 0):.0f} frames/s",
             f"updates {int(logs.get('train/updates', 0))}", f"elapsed {logs.get('train/elapsed_s', 0):.0f} s"]
    if "train/success" in logs:
        parts.append(f"train success {logs['train/success']:.2f}")
    if "eval/success" in last_eval:
        parts.append(f"last eval success {last_eval['eval/success']:.3f}")
    return "train: " + " | ".join(parts)


def refuse_resume_source(path: str) -> None:
    """What ``resume=`` names must be a training checkpoint: refused (one line) before anything is built."""
    state = load_checkpoint(resolve_checkpoint(path))
    if "agent" not in state:
        what = "only an actor (a best.pt)" if "actor" in state else "no trainer state"
        raise CheckpointError(f"{state['_path']}: holds {what}; resume= needs a run folder or its "
                              f"checkpoints/{LATEST}")


def _worlds(scenario: ScenarioConfig, episodes: list[EpisodeRef] | None = None) -> set[str]:
    """The world files a scenario config (or its listed episodes) draws on (:func:`world_file_key`)."""
    refs = episodes if episodes else (scenario.episodes if scenario.source == "named" and scenario.episodes
                                      else None)
    return {world_file_key(ref.world) for ref in refs} if refs else {world_file_key(scenario.world)}


def validation_world_warnings(cfg: TrainConfig) -> list[str]:
    """A run that trains in one world and validates in another: best.pt and the learning curve are chosen on
    the validation set, so a run pointed at a layout of one's own with ``scenario.world`` alone would be
    selected on the paper's training world (``evaluation.scenario`` is a group of its own)."""
    trained = _worlds(cfg.scenario)
    validated = _worlds(cfg.evaluation.scenario, cfg.evaluation.episodes)
    if not trained or not validated or trained & validated:
        return []
    first = sorted(validated)[0]
    name = next(iter(trained))
    hold = " evaluation.scenario.generator.holdout=[]" if cfg.evaluation.scenario.generator.holdout else ""
    fix = (f"add evaluation.scenario.world={name}{hold}" if cfg.scenario.source == "generator" else
           "point evaluation.scenario (or evaluation.episodes) at scenarios of that world")
    return [f"training in {', '.join(sorted(trained))} but validating in {first} "
            f"(best.pt and the learning curve are chosen there); to validate in the training world, {fix}"]


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(dcfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        cfg: TrainConfig = OmegaConf.to_object(dcfg)  # type: ignore[assignment]
        validate_train(cfg)
        if cfg.resume:  # a corrupt or missing checkpoint is refused before anything is built or written
            refuse_resume_source(cfg.resume)
        refuse_overwrite(run_dir, cfg.resume)
    except (ValueError, KeyError, CheckpointError, OmegaConfBaseException) as e:
        discard_run_dir(run_dir)
        print(f"config error: {user_message(e)}", file=sys.stderr)
        sys.exit(2)
    launcher = str(HydraConfig.get().launcher.get("_target_", ""))
    if "joblib" in launcher.lower() and cfg.collector.kind != "single":
        # joblib's loky workers cannot host the collector's own worker processes (their pipes break)
        print(f"train: collector.kind={cfg.collector.kind} cannot run inside a joblib sweep job; using 'single' "
              "(use hydra/launcher=submitit_local to keep multi-process collection)", file=sys.stderr)
        cfg.collector.kind = "single"
    if "joblib" in launcher.lower() and cfg.evaluation.background:  # the same holds for the evaluation worker
        print("train: evaluation.background cannot run inside a joblib sweep job; evaluating in the training "
              "process (use hydra/launcher=submitit_local to keep it)", file=sys.stderr)
        cfg.evaluation.background = False
    try:  # ... and for the scenario generator's workers; a world, scenario or episode the config names that
        # does not hold up is refused before the run starts
        trainer = Trainer(cfg, run_dir, scenario_processes=1 if "joblib" in launcher.lower() else None)
    except (ValueError, KeyError, PathError, CheckpointError) as e:
        discard_run_dir(run_dir)
        print(f"config error: {user_message(e)}", file=sys.stderr)
        sys.exit(2)
    for line in validation_world_warnings(cfg):
        warn(f"train: warning: {line}", trainer.log_path)
    with echo_stdout_to(trainer.log_path):  # the run folder keeps what the run printed
        try:
            summary = trainer.run()
        except CheckpointError as e:
            discard_run_dir(run_dir)
            print(f"checkpoint error: {e}", file=sys.stderr)
            sys.exit(2)
        if summary:
            print(f"run folder: {run_dir}")
            for k in ("checkpoint", "logs"):
                if k in summary:
                    print(f"{k}: {summary[k]}")
            print("evaluation: " + ", ".join(f"{k}={v:.3f}" for k, v in summary.items()
                                             if k.startswith(("eval/", "baseline_")) and isinstance(v, float)))
    if not summary:  # nothing left to train (a finished run resumed): no folder of its own is left for it
        discard_run_dir(run_dir)


if __name__ == "__main__":
    main()
