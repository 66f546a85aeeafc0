"""sfw_rl: the SFW planner, its simulator and the SAC agent that tunes its weights.

Importing the package first lets Intel MKL use its vector kernels on AMD CPUs (``mkl_on_amd``); it has to
happen before torch is imported, so it lives here, ahead of every module that imports torch. A script that
imports torch first gets a warning: its float32 matmuls run MKL's generic kernels there. It also fixes glibc
malloc's thresholds (``malloc_tuning``), so the tensors of each step reuse the pages of the last one."""

from sfw_rl import malloc_tuning as _malloc_tuning
from sfw_rl import mkl_on_amd as _mkl_on_amd

_malloc_tuning.enable()

if _mkl_on_amd.enable() == _mkl_on_amd.TOO_LATE:
    import warnings

    warnings.warn("torch was imported before sfw_rl, so Intel MKL runs its generic kernels on this AMD CPU: float32 "
                  "matmuls up to ~1.8x slower (the SAC update at batch 256: 60 instead of 108 updates/s on a Zen 5, "
                  "docs/benchmark-log.md). Import sfw_rl before torch; SFW_RL_MKL_ON_AMD=0 silences this",
                  RuntimeWarning, stacklevel=2)
