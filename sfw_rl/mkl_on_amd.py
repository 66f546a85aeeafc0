"""Let Intel MKL use its vector kernels on AMD CPUs.

torch's CPU wheels do their float32 matmuls in Intel MKL, and MKL picks its kernels only after asking
``mkl_serv_intel_cpu_true()`` whether the CPU is an Intel one. On AMD the answer is no, and MKL runs
slower generic kernels even where the CPU has AVX2 and FMA: on a Zen 2 EPYC the SAC update's
[2, 256, 256] matmul makes 64 GFLOP/s on one thread instead of 79, and the update at batch 256 runs 49
updates/s instead of 63 (docs/benchmark-log.md, 2026-12-17).

A one-line shared library that defines ``mkl_serv_intel_cpu_true`` to return 1, loaded into the process's
global symbol scope *before* torch, answers yes; MKL then picks its kernels from the CPU's instruction
flags as it does on Intel (AVX2 on Zen 2, AVX-512 on Zen 4). This is the workaround PyTorch's maintainers
give for AMD CPUs (there as ``LD_PRELOAD``; here without restarting the process).

``import sfw_rl`` calls :func:`enable` once, so every entry point (``python -m sfw_rl.*``, the collectors'
worker processes, the tests) gets it before its first ``import torch``; a script that imported torch first
is warned (:data:`TOO_LATE`). It never raises: where it cannot
apply it records why (:func:`status`; ``bench`` reports carry it as ``mkl_on_amd``). The library is built
once with the C compiler ``torch.compile`` needs anyway and cached under ``$XDG_CACHE_HOME/sfw_rl``.
``SFW_RL_MKL_ON_AMD=0`` turns it off (float32 matmuls then round as before on AMD).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ENV = "SFW_RL_MKL_ON_AMD"
SOURCE = "int mkl_serv_intel_cpu_true(void) { return 1; }\n"

TOO_LATE = "torch was imported before sfw_rl: too late to apply"

_status = "not tried"


def status() -> str:
    """What :func:`enable` did in this process: ``enabled`` or why not."""
    return _status


def is_amd(cpuinfo: str = "/proc/cpuinfo") -> bool:
    """Whether the first CPU in ``cpuinfo`` reports the vendor ``AuthenticAMD`` (Linux; False elsewhere)."""
    try:
        with open(cpuinfo) as f:
            for line in f:
                key, sep, value = line.partition(":")
                if sep and key.strip() == "vendor_id":
                    return value.strip() == "AuthenticAMD"
    except OSError:
        pass
    return False


def cache_root() -> Path:
    """This project's cache folder, ``$XDG_CACHE_HOME/sfw_rl`` (``~/.cache/sfw_rl``): this library, the
    generated scenario sets (``sfw_rl/worlds/scenario_cache.py``)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sfw_rl"


def _private(path: Path) -> bool:
    """Owned by this user and writable by nobody else: a library is only ever loaded from such a place
    (another user who could write it could run code in this process)."""
    st = path.stat()
    return st.st_uid == os.getuid() and not st.st_mode & 0o022


def find_c_compiler() -> str | None:
    """``$CC``, else the first of cc, gcc, clang on PATH; None when there is none."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def build_library(directory: Path | None = None) -> Path:
    """The shared library defining ``mkl_serv_intel_cpu_true``, compiled once (named by a hash of its
    source and compiler, so an edit or another compiler builds a new one) into a private directory: the
    cache, else ``$TMPDIR/sfw_rl-<uid>``. Written to a temporary name and renamed, so processes starting
    together never load a half-written file. Raises ``RuntimeError`` with the reason when there is no C
    compiler, it fails, or no private writable directory exists."""
    compiler = find_c_compiler()
    if not compiler:
        raise RuntimeError("no C compiler (cc, gcc or clang) on PATH")
    key = hashlib.sha256(f"{SOURCE}{compiler}{sys.platform}".encode()).hexdigest()[:12]
    bases = [directory] if directory else [cache_root(), Path(tempfile.gettempdir()) / f"sfw_rl-{os.getuid()}"]
    for base in bases:
        target = base / f"mkl_intel_cpu_true-{key}.so"
        try:
            base.mkdir(mode=0o700, parents=True, exist_ok=True)
            if not _private(base):
                continue
            if target.exists():
                if _private(target):
                    return target
                continue
            with tempfile.TemporaryDirectory(dir=base) as tmp:
                src, out = Path(tmp) / "shim.c", Path(tmp) / "shim.so"
                src.write_text(SOURCE)
                try:
                    run = subprocess.run([*shlex.split(compiler), "-shared", "-fPIC", "-O2", "-o", str(out), str(src)],
                                         capture_output=True, text=True, timeout=60)
                except FileNotFoundError as err:
                    raise RuntimeError(f"C compiler {compiler!r} not found") from err
                if run.returncode != 0:
                    raise RuntimeError(f"{compiler} failed: {run.stderr.strip().splitlines()[-1:]}")
                os.chmod(out, 0o755)
                os.replace(out, target)
            return target
        except OSError:
            continue  # not writable: the next place
    raise RuntimeError("no private writable directory for the library (cache or temporary directory)")


def switched_off(env: str, setting: str | None = None) -> str | None:
    """``off (ENV=value)`` when ``setting`` (else the environment variable ``env``, default on) turns a
    process-wide switch of this project off (``0``, ``false``, ``off``, ``no``); None when it is on."""
    setting = os.environ.get(env, "1") if setting is None else setting
    return f"off ({env}={setting})" if setting.strip().lower() in ("0", "false", "off", "no") else None


def enable(cpuinfo: str = "/proc/cpuinfo", setting: str | None = None) -> str:
    """Load the library into the global symbol scope when this is an AMD CPU on Linux and torch is not
    imported yet (MKL binds the function when torch loads; afterwards it is too late). ``setting`` overrides
    the ``SFW_RL_MKL_ON_AMD`` environment variable (``0`` = off). Returns :func:`status`."""
    global _status
    if _status == "enabled":
        return _status
    off = switched_off(ENV, setting)
    if off:
        _status = off
    elif not sys.platform.startswith("linux"):
        _status = f"not Linux ({sys.platform})"
    elif not is_amd(cpuinfo):
        _status = "not an AMD CPU"
    elif "torch" in sys.modules:
        _status = TOO_LATE
    else:
        try:
            ctypes.CDLL(str(build_library()), mode=os.RTLD_GLOBAL | os.RTLD_NOW)
            _status = "enabled"
        except (RuntimeError, OSError, subprocess.SubprocessError) as err:
            _status = f"failed: {err}"
    return _status
