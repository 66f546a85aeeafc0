"""``torch.compile`` as this project uses it: the floats a compiled function reads from its configs are
compile-time constants.

By default dynamo treats every Python float it reads (``self.cfg.robot_radius``, an SFM constant,
``math.pi``) as a graph input and wraps it in a fresh 0-d tensor on every call: ~30 of them per planner
rollout step, ~0.15 ms a call, 10-25% of a compiled planning cycle at the 16-64 rows of a collector worker
or an evaluation (docs/benchmark-log.md, 2026-12-18). Specialised, they are baked into the kernel, and the outputs are
bit-identical (tests/test_planner.py). The price is one graph per distinct set of values: a process that
plans with several planner configs compiles once for each (~15 s from inductor's cache), which is why what
differs from world to world (the map's origin, resolution and bounds) reaches the planner's graphs as
tensors, never as floats (one graph for every world). The switch is dynamo's own and process-wide, set
when this project first compiles something; the recompile limit per function is raised with it, so a
sequential sweep over planner settings keeps compiling instead of falling back to eager.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
import torch._dynamo

RECOMPILE_LIMIT = 64  # graphs per compiled function (dynamo's default: 8)


def compile_fn(fn: Callable, **kwargs: Any) -> Callable:
    """``torch.compile(fn, **kwargs)`` with the floats it reads specialised (see the module docstring)."""
    torch._dynamo.config.specialize_float = True
    torch._dynamo.config.recompile_limit = max(torch._dynamo.config.recompile_limit, RECOMPILE_LIMIT)
    return torch.compile(fn, **kwargs)
