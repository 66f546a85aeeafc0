"""Benchmarks (not tests), one module per slice; the command line is ``python -m sfw_rl.bench --help``.

- :mod:`~sfw_rl.bench.timing`: the shared clocks (calls per second; best-of-repeats seconds);
- :mod:`~sfw_rl.bench.common`: the machine description, peak memory and table every report carries;
- :mod:`~sfw_rl.bench.sim`, :mod:`~sfw_rl.bench.planner`, :mod:`~sfw_rl.bench.sac`, :mod:`~sfw_rl.bench.train`,
  :mod:`~sfw_rl.bench.checkpoint`: the slices' ``bench_*`` functions, re-exported here;
- :mod:`~sfw_rl.bench.record`: the cost of recording (``run``, ``run_eval_overhead``), not re-exported because it
  imports rerun;
- :mod:`~sfw_rl.bench.__main__`: the command line.

The slices import their heavy dependencies (torchrl, Hydra, the trainer) inside their functions, so importing
this package costs torch and the simulator only.
"""

from sfw_rl.bench.checkpoint import bench_checkpoint
from sfw_rl.bench.common import machine, peak_memory_mb
from sfw_rl.bench.planner import PLANNER_MODES, bench_planner
from sfw_rl.bench.sac import bench_sac
from sfw_rl.bench.sim import bench_sim, crowd_scenario
from sfw_rl.bench.train import bench_train

__all__ = [
    "PLANNER_MODES",
    "bench_checkpoint",
    "bench_planner",
    "bench_sac",
    "bench_sim",
    "bench_train",
    "crowd_scenario",
    "machine",
    "peak_memory_mb",
]
