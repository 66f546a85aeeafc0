"""sfw_rl: the SFW planner, its simulator and the SAC agent that tunes its weights.

Importing the package first lets Intel MKL use its vector kernels on AMD CPUs (``mkl_on_amd``); it has to
happen before torch is imported, so it lives here, ahead of every module that imports torch."""

from sfw_rl import mkl_on_amd as _mkl_on_amd

_mkl_on_amd.enable()
