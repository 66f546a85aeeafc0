"""SAC gradient updates/s: the training's update (eager and compiled) against TorchRL's ``SACLoss``."""

from __future__ import annotations

import time

import torch

from sfw_rl.bench.timing import device_sync


def bench_sac(device: str = "cpu", batch_sizes=(256, 32), min_time: float = 2.0,
              impls=("sacloss", "eager", "compile", "bfloat16")) -> list[dict]:
    """SAC gradient updates/s (actor, twin critics, alpha, target update, sampling included) on a filled
    replay buffer: ``eager`` / ``compile`` = the training's update (``agent/sac.py``: tensor-only loss,
    ensemble critic, per-network clipping; ``agent.compile``), ``bfloat16`` = eager with
    ``agent.matmul_dtype=bfloat16`` (hidden-layer matmuls in bfloat16), ``sacloss`` = TorchRL's ``SACLoss`` over a
    ``TensorDictReplayBuffer`` with one Adam and one clip over all parameters (the update before issue 16)."""
    import tempfile
    from pathlib import Path

    from tensordict import TensorDict
    from torch import nn
    from torchrl.data import Bounded, LazyTensorStorage, TensorDictReplayBuffer
    from torchrl.modules import MLP, ValueOperator
    from torchrl.objectives import SACLoss, SoftUpdate

    from sfw_rl.agent.config import AgentConfig
    from sfw_rl.agent.replay import MemmapReplay
    from sfw_rl.agent.sac import SAC, Learner, make_actor

    sync = device_sync(device)
    spec = Bounded(low=torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]), high=torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0]),
                   shape=(5,), device=device)
    n = 10_000
    data = {"observation": torch.randn(n, 59), "action": spec.rand((n,)).cpu(), "reward": torch.randn(n),
            "next_observation": torch.randn(n, 59), "terminated": torch.zeros(n, dtype=torch.bool),
            "discount": torch.full((n,), 0.99)}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for impl in impls:
            for bs in batch_sizes:
                cfg = AgentConfig(batch_size=bs, compile=impl == "compile",
                                  matmul_dtype="bfloat16" if impl == "bfloat16" else "float32")
                if impl == "sacloss":
                    actor = make_actor(59, spec, cfg).to(device)
                    qnet = MLP(in_features=64, out_features=1, num_cells=list(cfg.hidden), activation_class=nn.ReLU)
                    loss = SACLoss(actor_network=actor, qvalue_network=ValueOperator(qnet, ["observation", "action"]),
                                   num_qvalue_nets=2, loss_function="l2", delay_qvalue=True).to(device)
                    loss.make_value_estimator(gamma=cfg.gamma)
                    target = SoftUpdate(loss, tau=cfg.tau)
                    opt = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
                    td = TensorDict({"observation": data["observation"], "action": data["action"],
                                     "next": {"observation": data["next_observation"],
                                              "reward": data["reward"][:, None],
                                              "done": data["terminated"][:, None],
                                              "terminated": data["terminated"][:, None]}}, batch_size=[n])
                    buf = TensorDictReplayBuffer(storage=LazyTensorStorage(n), batch_size=bs)
                    buf.extend(td)

                    def update(buf=buf, loss=loss, opt=opt, target=target) -> None:
                        out = loss(buf.sample().to(device))
                        opt.zero_grad()
                        (out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]).backward()
                        torch.nn.utils.clip_grad_norm_(loss.parameters(), 10.0)
                        opt.step()
                        target.step()
                else:
                    learner = Learner(SAC(make_actor(59, spec, cfg), 59, 5, cfg).to(device), cfg, device)
                    buf = MemmapReplay(n, Path(tmp) / f"{impl}_{bs}", undo_rows=0)
                    buf.extend(data)

                    def update(buf=buf, learner=learner, bs=bs) -> None:
                        learner.step(buf.sample(bs, device))

                start = time.perf_counter()
                for _ in range(3):  # warm-up (and, compiled, the compilation)
                    update()
                warm = time.perf_counter() - start
                rate, cpu_rate = 0.0, 0.0
                for _ in range(3):  # best of 3; CPU-time rate too, which other work on the cores moves less
                    c0, t0, k = time.process_time(), time.perf_counter(), 0
                    while time.perf_counter() - t0 < min_time / 3:
                        update()
                        k += 1
                    sync()
                    rate = max(rate, k / (time.perf_counter() - t0))
                    cpu_rate = max(cpu_rate, k / max(time.process_time() - c0, 1e-9))
                rows.append({"bench": "sac", "device": device, "impl": impl, "batch": bs, "updates_per_s": rate,
                             "updates_per_cpu_s": cpu_rate, "warmup_s": warm, "threads": torch.get_num_threads()})
                print(f"sac {impl:8s} B={bs:4d}: {rate:7.1f} updates/s, {cpu_rate:7.1f} per CPU-second "
                      f"(warm-up {warm:.1f} s)", flush=True)
    return rows
