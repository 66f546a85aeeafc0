"""SAC gradient updates/s: the training's update (eager and compiled) against TorchRL's ``SACLoss``."""

from __future__ import annotations

import time

import torch

from sfw_rl.bench.timing import best_seconds, device_sync

OBS, ACT = 59, 5  # the benchmark's observation and action sizes (the paper's observation)


def _layer_products(sizes: list[int]) -> list[int]:
    return [a * b for a, b in zip(sizes[:-1], sizes[1:], strict=True)]


def update_gemm_flops(obs_size: int, n_act: int, hidden: list[int], batch: int, critics: int = 2,
                      output_layers_only: bool = False) -> int:
    """Floating-point operations of the matrix multiplies in one SAC update (``agent/sac.py``), counted
    from the layer sizes: what no implementation of the same networks and batch can skip.

    Actor (obs -> hidden -> 2 x n_act): a forward on s' for the target and one on s with its backward
    (weight gradients of every layer, input gradients of all but the first: s needs none). Each critic
    (obs + n_act -> hidden -> 1): the target's forward on (s', a'), the Q(s, a) forward with weight
    gradients and input gradients above the first layer, and the actor loss's pass through frozen weights
    (forward and input gradients down to the action, no weight gradients). 2 flops per multiply-add.
    ``output_layers_only``: the share of the output layers, which stay float32 under bfloat16 matmuls."""
    actor = _layer_products([obs_size, *hidden, 2 * n_act])
    critic = _layer_products([obs_size + n_act, *hidden, 1])
    if output_layers_only:
        actor = [0] * (len(actor) - 1) + actor[-1:]
        critic = [0] * (len(critic) - 1) + critic[-1:]
    actor_macs = 3 * sum(actor) + sum(actor[1:])
    critic_macs = 3 * sum(critic) + sum(critic[1:]) + 2 * sum(critic)
    return 2 * batch * (actor_macs + critics * critic_macs)


def gemm_gflops(batch: int, width: int, dtype: torch.dtype = torch.float32, device: str = "cpu",
                min_time: float = 0.3) -> float:
    """This machine's rate (GFLOP/s, current torch threads) of the update's dominant matmul: the critic
    ensemble's hidden layer, [2, batch, width] x [2, width, width] (``torch.baddbmm``)."""
    h = torch.randn(2, batch, width, device=device, dtype=dtype)
    w = torch.randn(2, width, width, device=device, dtype=dtype)
    b = torch.randn(2, 1, width, device=device, dtype=dtype)
    best = best_seconds(lambda: torch.baddbmm(b, h, w), repeats=3, min_time=min_time, sync=device_sync(device))
    return 2 * 2 * batch * width * width / best / 1e9


def bench_sac(device: str = "cpu", batch_sizes=(256, 32), min_time: float = 2.0,
              impls=("sacloss", "eager", "compile", "bfloat16", "compile_bfloat16")) -> list[dict]:
    """SAC gradient updates/s (actor, twin critics, alpha, target update, sampling included) on a filled
    replay buffer: ``eager`` / ``compile`` = the training's update (``agent/sac.py``: tensor-only loss,
    ensemble critic, per-network clipping; ``agent.compile``), ``bfloat16`` = eager with
    ``agent.matmul_dtype=bfloat16`` (hidden-layer matmuls in bfloat16), ``compile_bfloat16`` = both options,
    ``sacloss`` = TorchRL's ``SACLoss`` over a
    ``TensorDictReplayBuffer`` with one Adam and one clip over all parameters (the update before issue 16).

    Each row also carries the update's roofline: its matmul flops (:func:`update_gemm_flops`) over this
    machine's measured matmul rate (:func:`gemm_gflops`; under ``bfloat16`` the hidden layers at its bfloat16
    rate, the output layers at float32's) give the updates/s an
    update with no other cost would reach (``ceiling_updates_per_s``), and the measured rate's share of it.
    The matmul rate is measured right before each row's timing, not once: a VM's speed moves by up to 2.5x
    within minutes (docs/benchmark-log.md, 2026-12-25), and the share is only meaningful against the rate of
    the same minutes."""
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
    data = {"observation": torch.randn(n, OBS), "action": spec.rand((n,)).cpu(), "reward": torch.randn(n),
            "next_observation": torch.randn(n, OBS), "terminated": torch.zeros(n, dtype=torch.bool),
            "discount": torch.full((n,), 0.99)}
    rows = []
    hidden = list(AgentConfig().hidden)
    gemm_time = min(0.3, min_time / 3)  # the matmul rate's own measurement, before each row
    with tempfile.TemporaryDirectory() as tmp:
        for impl in impls:
            for bs in batch_sizes:
                bf16 = impl.endswith("bfloat16")
                cfg = AgentConfig(batch_size=bs, compile=impl.startswith("compile"),
                                  matmul_dtype="bfloat16" if bf16 else "float32")
                if impl == "sacloss":
                    actor = make_actor(OBS, spec, cfg).to(device)
                    qnet = MLP(in_features=OBS + ACT, out_features=1, num_cells=list(cfg.hidden),
                               activation_class=nn.ReLU)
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
                    learner = Learner(SAC(make_actor(OBS, spec, cfg), OBS, ACT, cfg).to(device), cfg, device)
                    buf = MemmapReplay(n, Path(tmp) / f"{impl}_{bs}", undo_rows=0)
                    buf.extend(data)

                    def update(buf=buf, learner=learner, bs=bs) -> None:
                        learner.step(buf.sample(bs, device))

                start = time.perf_counter()
                for _ in range(3):  # warm-up (and, compiled, the compilation)
                    update()
                warm = time.perf_counter() - start
                rates = {dtype: gemm_gflops(bs, hidden[-1], dtype, device, min_time=gemm_time)
                         for dtype in ([torch.float32, torch.bfloat16] if bf16 else [torch.float32])}
                rate, cpu_rate = 0.0, 0.0
                for _ in range(3):  # best of 3; CPU-time rate too, which other work on the cores moves less
                    c0, t0, k = time.process_time(), time.perf_counter(), 0
                    while time.perf_counter() - t0 < min_time / 3:
                        update()
                        k += 1
                    sync()
                    rate = max(rate, k / (time.perf_counter() - t0))
                    cpu_rate = max(cpu_rate, k / max(time.process_time() - c0, 1e-9))
                flops = update_gemm_flops(OBS, ACT, list(cfg.hidden), bs)
                gflops = rates[torch.float32]
                if bf16:  # hidden layers at the bfloat16 rate, output layers at float32's
                    out_flops = update_gemm_flops(OBS, ACT, list(cfg.hidden), bs, output_layers_only=True)
                    gflops = rates[torch.bfloat16]
                    seconds = (flops - out_flops) / (gflops * 1e9) + out_flops / (rates[torch.float32] * 1e9)
                else:
                    seconds = flops / (gflops * 1e9)
                ceiling = 1.0 / seconds
                rows.append({"bench": "sac", "device": device, "impl": impl, "batch": bs, "updates_per_s": rate,
                             "updates_per_cpu_s": cpu_rate, "warmup_s": warm, "threads": torch.get_num_threads(),
                             "gemm_gflop_per_update": flops / 1e9, "gemm_gflops": gflops,
                             "gemm_gflops_float32": rates[torch.float32],
                             "ceiling_updates_per_s": ceiling, "of_ceiling": rate / ceiling})
                print(f"sac {impl:16s} B={bs:4d}: {rate:7.1f} updates/s, {cpu_rate:7.1f} per CPU-second "
                      f"(warm-up {warm:.1f} s); matmuls {flops / 1e9:.3f} GFLOP at {gflops:.0f} GFLOP/s -> "
                      f"ceiling {ceiling:.0f} updates/s ({rate / ceiling:.0%} of it)", flush=True)
    return rows
