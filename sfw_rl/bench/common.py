"""What every benchmark report carries: the machine it ran on, the peak memory, a plain table."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import torch

from sfw_rl import malloc_tuning, mkl_on_amd


def cpu_model(cpuinfo: str = "/proc/cpuinfo") -> str:
    """The CPU's model name with its family and model numbers: cloud VMs often report a generic name
    ("AMD EPYC") that says nothing of the generation, and generations differ 2-3x on compiled code."""
    try:
        text = Path(cpuinfo).read_text()
    except OSError:
        return platform.processor() or platform.machine()
    fields: dict[str, str] = {}
    for line in text.splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() not in fields:
            fields[key.strip()] = value.strip()
    name = fields.get("model name", platform.processor() or platform.machine())
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name


def machine() -> dict:
    """The machine a benchmark ran on: CPU model, cores, torch's vector instruction set (AVX2, AVX512...),
    whether MKL runs its vector kernels on an AMD CPU (``sfw_rl.mkl_on_amd``; they move float32 matmul
    rates by ~30% there), whether glibc malloc keeps freed pages (``sfw_rl.malloc_tuning``), torch and its
    threads, Python, and the GPU when there is one."""
    info = {"cpu": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "mkl_on_amd": mkl_on_amd.status(), "malloc_tuning": malloc_tuning.status(), "cores": os.cpu_count(),
            "torch": torch.__version__, "threads": torch.get_num_threads(), "python": platform.python_version()}
    if torch.cuda.is_available():
        info["gpu"] = torch.cuda.get_device_name(0)
    return info


def peak_memory_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def print_table(rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(rows[0])
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(f"{r[k]:.1f}" if isinstance(r[k], float) else str(r[k]) for k in keys))
