"""Schema of the agent config group: the algorithm (sac, td3, ppo) and its settings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

ALGORITHMS = ("sac", "td3", "ppo")
CRITIC_LOSSES = ("l2", "smooth_l1")
MATMUL_DTYPES = ("float32", "bfloat16")


@dataclass
class TD3Config:
    """TD3 (TorchRL ``TD3Loss``) settings. TD3 acts in the unit box [-1, 1]^5 mapped affinely onto the weight
    ranges, so both noises are in half-ranges of each weight, as in the TD3 paper's [-1, 1] actions."""

    policy_noise: float = 0.2  # target-policy smoothing noise (std)
    noise_clip: float = 0.5
    exploration_noise: float = 0.1  # Gaussian noise of the collector's actions (std)
    policy_delay: int = 2  # critic updates per actor (and target) update


@dataclass
class PPOConfig:
    """PPO (TorchRL ``ClipPPOLoss`` + ``GAE``) settings; PPO learns from each collected batch only."""

    clip_epsilon: float = 0.2
    gae_lambda: float = 0.95
    epochs: int = 10  # passes over each collected batch
    minibatch_size: int = 256
    entropy_coef: float = 1e-3
    critic_coef: float = 0.5
    normalize_advantage: bool = True


@dataclass
class AgentConfig:
    """The learning algorithm (``agent.algorithm``) and its settings.

    The fields shared by the algorithms sit at the top level; ``td3`` and ``ppo`` hold what only they use.
    Defaults follow TorchRL's sota SAC example and the paper; ``agent=td3`` / ``agent=ppo`` switch the
    algorithm (conf/agent/)."""

    algorithm: str = "sac"  # sac | td3 | ppo
    hidden: list[int] = field(default_factory=lambda: [256, 256])
    lr: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005  # target-network soft update rate (sac, td3)
    alpha_init: float = 0.2  # sac: initial entropy temperature
    fixed_alpha: bool = False  # sac
    batch_size: int = 256  # sac, td3: replay sample per update
    buffer_size: int = 1_000_000  # sac, td3
    updates_per_batch: int = 16  # sac, td3: gradient steps per collected batch
    warmup_frames: int = 2_000  # sac, td3: uniformly random weights before learning starts
    random_prob: float = 0.3  # sac, td3: after warm-up, probability of a random action ...
    random_decay_frames: float = 20_000  # ... decaying as exp(-frames / this)
    # gradient-norm clipping, each network on its own (0 = off); one norm over actor + critics would let
    # the critics' large gradients scale the actor's down
    actor_max_grad_norm: float = 10.0
    critic_max_grad_norm: float = 10.0
    # sac: the critic's regression loss against the TD target, as TorchRL's SACLoss(loss_function=...):
    # "l2" (squared error, the paper's) or "smooth_l1" (Huber with beta 1: a -400 collision target pulls the
    # critic with a bounded gradient instead of one 400x the typical step's)
    critic_loss: str = "l2"
    # sac: dtype of the hidden layers' matmuls in the update (float32 master weights either way): "bfloat16"
    # needs a CPU with bfloat16 matmuls (AVX512-BF16, AMX) or a GPU; with agent.compile on a Zen 5 it is ~1.5x
    # the compiled float32 update at batch 256; emulated (AVX2) it is ~13x slower (README "Benchmarks")
    matmul_dtype: str = "float32"
    reward_scale: float = 1.0  # sac: rewards are multiplied by this in the TD target only (not in the logs)
    n_steps: int = 1  # sac, td3: n-step returns (TorchRL MultiStep on the collected batches); 1 = one-step TD
    # sac: torch.compile the whole update (gradients, clipping, Adam, target) into one graph, ~5-40 s once per
    # process; on this project's 2-core Zen 5 VM ~1.2-1.5x eager's updates/s at batch 256 (README "Benchmarks")
    compile: bool = False
    cudagraphs: bool = False  # sac on CUDA: also capture the compiled step in a CUDA graph ("reduce-overhead")
    td3: TD3Config = field(default_factory=TD3Config)
    ppo: PPOConfig = field(default_factory=PPOConfig)

    @property
    def off_policy(self) -> bool:
        """Learns from a replay buffer (sac, td3) rather than from each batch once (ppo)."""
        return self.algorithm != "ppo"

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"agent.algorithm: expected one of {ALGORITHMS}, got {self.algorithm!r}")
        for name in ("lr", "batch_size", "buffer_size", "updates_per_batch", "alpha_init"):
            if not 0 < getattr(self, name) < math.inf:  # "not > 0": a NaN is refused too
                raise ValueError(f"agent.{name}: must be > 0 and finite, got {getattr(self, name)}")
        if not 0 < self.tau <= 1:  # the target critic moves this fraction of the way each update
            raise ValueError(f"agent.tau: must lie in (0, 1], got {self.tau}")
        if not self.random_decay_frames > 0:  # inf: the random-action probability never decays
            raise ValueError(f"agent.random_decay_frames: must be > 0, got {self.random_decay_frames}")
        if self.warmup_frames < 0:
            raise ValueError(f"agent.warmup_frames: must be >= 0, got {self.warmup_frames}")
        if not self.hidden or min(self.hidden) <= 0:
            raise ValueError(f"agent.hidden: expected a non-empty list of layer widths > 0, got {list(self.hidden)}")
        if not (self.actor_max_grad_norm >= 0 and self.critic_max_grad_norm >= 0):
            raise ValueError("agent.actor_max_grad_norm / agent.critic_max_grad_norm: must be >= 0 (0 = off)")
        if self.critic_loss not in CRITIC_LOSSES:
            raise ValueError(f"agent.critic_loss: expected one of {CRITIC_LOSSES}, got {self.critic_loss!r}")
        if self.matmul_dtype not in MATMUL_DTYPES:
            raise ValueError(f"agent.matmul_dtype: expected one of {MATMUL_DTYPES}, got {self.matmul_dtype!r}")
        if not 0 < self.reward_scale < math.inf:
            raise ValueError(f"agent.reward_scale: must be > 0, got {self.reward_scale}")
        if self.algorithm != "sac" and (self.critic_loss != "l2" or self.reward_scale != 1.0
                                        or self.matmul_dtype != "float32"):
            raise ValueError("agent.critic_loss / agent.reward_scale / agent.matmul_dtype: only the sac update "
                             f"uses them, not {self.algorithm}")
        if self.n_steps < 1:
            raise ValueError(f"agent.n_steps: must be >= 1, got {self.n_steps}")
        if self.compile and self.algorithm != "sac":
            raise ValueError(f"agent.compile: only the sac update is compiled, not {self.algorithm}")
        if self.cudagraphs and not self.compile:
            raise ValueError("agent.cudagraphs: needs agent.compile=true")
        if not 0 <= self.random_prob <= 1:
            raise ValueError(f"agent.random_prob: must lie in [0, 1], got {self.random_prob}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"agent.gamma: must lie in (0, 1], got {self.gamma}")
        if self.algorithm == "td3":
            t = self.td3
            if t.policy_noise < 0 or t.noise_clip < 0 or t.exploration_noise < 0:
                raise ValueError("agent.td3.policy_noise / noise_clip / exploration_noise: must be >= 0")
            if t.policy_delay < 1:
                raise ValueError(f"agent.td3.policy_delay: must be >= 1, got {t.policy_delay}")
        if self.algorithm == "ppo":
            p = self.ppo
            if self.n_steps != 1:
                raise ValueError("agent.n_steps: ppo's GAE already looks ahead (agent.ppo.gae_lambda); keep 1")
            if not 0 < p.clip_epsilon < 1:
                raise ValueError(f"agent.ppo.clip_epsilon: must lie in (0, 1), got {p.clip_epsilon}")
            if not 0 <= p.gae_lambda <= 1:
                raise ValueError(f"agent.ppo.gae_lambda: must lie in [0, 1], got {p.gae_lambda}")
            if p.epochs < 1 or p.minibatch_size < 1:
                raise ValueError("agent.ppo.epochs / agent.ppo.minibatch_size: must be >= 1")
            if p.entropy_coef < 0 or p.critic_coef < 0:
                raise ValueError("agent.ppo.entropy_coef / agent.ppo.critic_coef: must be >= 0")
