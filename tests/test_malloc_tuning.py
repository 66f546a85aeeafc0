"""glibc malloc's fixed thresholds (sfw_rl/malloc_tuning.py): a process that allocates and frees the same
tensors over and over touches fresh pages only the first time, and the setting can be turned off."""

import json
import os
import subprocess
import sys

import pytest

from sfw_rl import malloc_tuning

glibc_only = pytest.mark.skipif(malloc_tuning._glibc() is None, reason="not glibc")

# Run in a fresh process: 100 blocks of 1 MiB from malloc itself, written and freed (newest first, as a
# step's temporaries go), ten rounds; then the same in torch tensors. It prints the minor page faults of the
# last six rounds of each. Untuned glibc trims the freed blocks off its heap's top (they exceed its largest
# adaptive trim threshold, 64 MiB), so every round faults its 25,600 pages in anew (measured: 25,569 a
# round, glibc 2.36); tuned, the heap keeps them and later rounds fault none.
BLOCKS, BLOCK_BYTES, ROUNDS_WARM, ROUNDS_MEASURED = 100, 1 << 20, 4, 6
ROUNDS = f"""
import ctypes, json, resource
import sfw_rl, torch
from sfw_rl import malloc_tuning
libc = ctypes.CDLL("libc.so.6")
libc.malloc.restype = ctypes.c_void_p
libc.free.argtypes = [ctypes.c_void_p]
def raw():
    blocks = [libc.malloc({BLOCK_BYTES}) for _ in range({BLOCKS})]
    for p in blocks:
        ctypes.memset(p, 1, {BLOCK_BYTES})
    for p in reversed(blocks):
        libc.free(p)
def tensors():
    blocks = [torch.ones({BLOCK_BYTES} // 4) for _ in range({BLOCKS})]
    del blocks
def faults(rounds):
    for _ in range({ROUNDS_WARM}):
        rounds()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range({ROUNDS_MEASURED}):
        rounds()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
print(json.dumps({{"status": malloc_tuning.status(), "malloc": faults(raw), "torch": faults(tensors)}}))
"""


def _run(setting: str) -> dict:
    env = {**os.environ, malloc_tuning.ENV: setting}
    out = subprocess.run([sys.executable, "-c", ROUNDS], env=env, capture_output=True, text=True, timeout=300,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@glibc_only
def test_freed_tensors_are_reused_without_page_faults():
    tuned, untuned = _run("1"), _run("0")
    assert tuned["status"] == "enabled"
    assert untuned["status"] == f"off ({malloc_tuning.ENV}=0)"
    pages = ROUNDS_MEASURED * BLOCKS * BLOCK_BYTES // 4096  # what the measured rounds touch: 153,600
    assert untuned["malloc"] > pages * 0.9  # the pattern does make untuned glibc hand its pages back
    assert tuned["malloc"] < 100 and tuned["torch"] < 100  # the heap reuses them, torch's tensors included


def test_this_test_process_has_it_where_it_applies():
    """conftest imports sfw_rl, which enables it on glibc unless the variable turns it off."""
    if malloc_tuning._glibc() is not None and os.environ.get(malloc_tuning.ENV, "1") != "0":
        assert malloc_tuning.status() == "enabled"
    else:
        assert malloc_tuning.status() != "enabled"


def test_refusals_name_their_reason(monkeypatch):
    monkeypatch.setattr(malloc_tuning, "_status", "not tried")
    assert malloc_tuning.enable(setting="off") == f"off ({malloc_tuning.ENV}=off)"
    monkeypatch.setattr(malloc_tuning, "_status", "not tried")
    monkeypatch.setattr(malloc_tuning, "_glibc", lambda: None)
    assert malloc_tuning.enable(setting="1").startswith("not glibc")


def test_bench_reports_carry_it():
    from sfw_rl.bench.common import machine

    assert machine()["malloc_tuning"] == malloc_tuning.status()
