"""Schemas of the agent, collector and logger config groups."""

from __future__ import annotations

from dataclasses import dataclass, field

COLLECTOR_KINDS = ("single", "parallel_env", "multi_sync", "multi_async")
LOGGER_BACKENDS = ("csv", "tensorboard", "none")


@dataclass
class SACConfig:
    """Soft Actor-Critic settings (TorchRL SACLoss); defaults from TorchRL's SAC example and the paper."""

    hidden: list[int] = field(default_factory=lambda: [256, 256])
    lr: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005  # target-network soft update rate
    alpha_init: float = 0.2
    fixed_alpha: bool = False
    batch_size: int = 256
    buffer_size: int = 1_000_000
    updates_per_batch: int = 16  # gradient steps per collected batch
    warmup_frames: int = 2_000  # uniformly random weights before learning starts
    random_prob: float = 0.3  # after warm-up, probability of a random action ...
    random_decay_frames: float = 20_000  # ... decaying as exp(-frames / this)
    # gradient-norm clipping, each network on its own (0 = off); one norm over actor + critics would let
    # the critics' large gradients scale the actor's down
    actor_max_grad_norm: float = 10.0
    critic_max_grad_norm: float = 10.0
    n_steps: int = 1  # n-step returns (TorchRL MultiStep on the collected batches); 1 = one-step TD
    compile: bool = False  # torch.compile the update's loss (forward + backward): ~3x updates/s, ~20 s once
    cudagraphs: bool = False  # on CUDA, also capture the compiled step in a CUDA graph ("reduce-overhead")

    def validate(self) -> None:
        for name in ("lr", "tau", "batch_size", "buffer_size", "updates_per_batch"):
            if getattr(self, name) <= 0:
                raise ValueError(f"agent.{name}: must be > 0, got {getattr(self, name)}")
        if self.actor_max_grad_norm < 0 or self.critic_max_grad_norm < 0:
            raise ValueError("agent.actor_max_grad_norm / agent.critic_max_grad_norm: must be >= 0 (0 = off)")
        if self.n_steps < 1:
            raise ValueError(f"agent.n_steps: must be >= 1, got {self.n_steps}")
        if self.cudagraphs and not self.compile:
            raise ValueError("agent.cudagraphs: needs agent.compile=true")
        if not 0 <= self.random_prob <= 1:
            raise ValueError(f"agent.random_prob: must lie in [0, 1], got {self.random_prob}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"agent.gamma: must lie in (0, 1], got {self.gamma}")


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


@dataclass
class LoggerConfig:
    backend: str = "csv"  # csv | tensorboard | none
    progress: bool = True  # tqdm progress bar
    # without the bar (logs under nohup, CI): one plain status line every this many frames (0 = none)
    print_every_frames: int = 10_000

    def validate(self) -> None:
        if self.backend not in LOGGER_BACKENDS:
            raise ValueError(f"logger.backend: expected one of {LOGGER_BACKENDS}, got {self.backend!r}")
