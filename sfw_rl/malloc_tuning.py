"""Keep glibc's malloc from handing freed tensor memory back to the kernel between steps.

torch's CPU tensors come from ``posix_memalign``, so glibc's malloc owns them. By default it returns the
free memory at the top of its heap to the kernel (``brk`` shrinks) once that exceeds a trim threshold it
adjusts on the fly, and maps blocks above another adaptive threshold with ``mmap`` of their own. Either
way the next step's tensors of the same sizes land on fresh pages, and the kernel zeroes every 4 KiB page
on its first touch: a minor page fault. Whether a process falls into that cycle depends on the order of
its earlier allocations, so two runs of the same command differ: a compiled SAC update at batch 256 ran
either 0-42 or 312-948 faults per update (4 of 32 processes on a Zen 5, one CPU thread), with ~10 extra
``brk`` calls per update in the slow ones (``strace -c``) and up to 2 ms of kernel time in a ~8 ms
update. A planner process at B = 1024 took 1,500-2,300 faults per plan, or none (docs/benchmark-log.md,
2026-12-25). One fault costs 2.2-3.0 us here.

:func:`enable` (called by ``import sfw_rl``) fixes both thresholds with ``mallopt``: blocks up to 32 MiB
(glibc's largest allowed mmap threshold, and the top of its own adaptive range) come from the heap, and
the heap keeps up to 1 GiB of free memory at its top instead of trimming it. The price is that a process
keeps the memory of its peak working set until it exits, which allocators such as jemalloc and tcmalloc
do too. It can be applied at any time (unlike ``mkl_on_amd``, it does not need to precede torch), never
raises, and records what it did (:func:`status`; ``bench`` reports carry it as ``malloc_tuning``).
``SFW_RL_MALLOC_TUNING=0`` turns it off. Without glibc (macOS, musl) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

from sfw_rl.mkl_on_amd import switched_off

ENV = "SFW_RL_MALLOC_TUNING"
# glibc's mallopt parameters (malloc.h)
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 32 << 20  # glibc refuses more (HEAP_MAX_SIZE / 2 on 64-bit)
TRIM_THRESHOLD = 1 << 30

_status = "not tried"


def status() -> str:
    """What :func:`enable` did in this process: ``enabled`` or why not."""
    return _status


def _glibc() -> ctypes.CDLL | None:
    """The process's C library when it is glibc (the only one whose ``mallopt`` takes these parameters)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.gnu_get_libc_version.restype = ctypes.c_char_p
        libc.gnu_get_libc_version()
    except (OSError, AttributeError):
        return None
    return libc


def enable(setting: str | None = None) -> str:
    """Fix glibc's mmap and trim thresholds (see the module docstring); ``setting`` overrides the
    ``SFW_RL_MALLOC_TUNING`` environment variable (``0`` = off). Returns :func:`status`."""
    global _status
    if _status == "enabled":
        return _status
    off = switched_off(ENV, setting)
    if off:
        _status = off
        return _status
    libc = _glibc()
    if libc is None:
        _status = f"not glibc ({sys.platform})"
        return _status
    # the mmap threshold first: setting either one ends glibc's adaptive thresholds, and the trim threshold
    # alone would leave every block above the default 128 KiB mapped and unmapped on its own (measured:
    # ~1,440 faults per update). glibc refuses an mmap threshold only before changing anything, and never
    # refuses a trim threshold, so a refusal here leaves malloc as it was
    if libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) != 1 or libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) != 1:
        _status = "failed: mallopt refused the thresholds"
    else:
        _status = "enabled"
    return _status
