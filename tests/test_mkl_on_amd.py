"""MKL's vector kernels on AMD CPUs (sfw_rl/mkl_on_amd.py): the vendor read, the library's answer, when it
applies and when it refuses, and that float32 matmuls stay correct with it."""

import ctypes
import json
import os
import subprocess
import sys

import pytest

from sfw_rl import mkl_on_amd

AMD = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\n\nprocessor\t: 1\nvendor_id\t: AuthenticAMD\n"
INTEL = "processor\t: 0\nvendor_id\t: GenuineIntel\ncpu family\t: 6\n"
needs_cc = pytest.mark.skipif(mkl_on_amd.find_c_compiler() is None, reason="no C compiler")


def test_vendor_is_read_from_cpuinfo(tmp_path):
    (tmp_path / "amd").write_text(AMD)
    (tmp_path / "intel").write_text(INTEL)
    assert mkl_on_amd.is_amd(str(tmp_path / "amd"))
    assert not mkl_on_amd.is_amd(str(tmp_path / "intel"))
    assert not mkl_on_amd.is_amd(str(tmp_path / "missing"))


def test_this_test_process_has_it_where_it_applies():
    """conftest imports sfw_rl before torch, so on an AMD CPU the suite runs with MKL's vector kernels."""
    if mkl_on_amd.is_amd() and os.environ.get(mkl_on_amd.ENV, "1") != "0":
        assert mkl_on_amd.status() == "enabled"
    else:
        assert mkl_on_amd.status() != "enabled"


@needs_cc
def test_library_answers_intel_and_is_built_once(tmp_path):
    path = mkl_on_amd.build_library(tmp_path)
    assert ctypes.CDLL(str(path)).mkl_serv_intel_cpu_true() == 1
    stamp = path.stat().st_mtime_ns
    assert mkl_on_amd.build_library(tmp_path) == path and path.stat().st_mtime_ns == stamp
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left behind


@needs_cc
def test_a_directory_others_can_write_is_never_used(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    with pytest.raises(RuntimeError, match="no private writable directory"):
        mkl_on_amd.build_library(shared)
    assert not list(shared.iterdir())


def test_refusals_name_their_reason(tmp_path, monkeypatch):
    (tmp_path / "amd").write_text(AMD)
    (tmp_path / "intel").write_text(INTEL)
    monkeypatch.setattr(mkl_on_amd, "_status", "not tried")
    assert mkl_on_amd.enable(str(tmp_path / "amd"), setting="0") == "off (SFW_RL_MKL_ON_AMD=0)"
    assert mkl_on_amd.enable(str(tmp_path / "intel"), setting="1") == "not an AMD CPU"
    # this process imported torch long ago: MKL has bound the function already
    too_late = mkl_on_amd.enable(str(tmp_path / "amd"), setting="1")
    assert too_late == "torch was imported before sfw_rl: too late to apply"
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    with pytest.raises(RuntimeError, match="not found"):
        mkl_on_amd.build_library(tmp_path / "cache")


@needs_cc
def test_enabled_in_a_fresh_process_and_matmuls_stay_exact(tmp_path):
    """Forced on (an AMD cpuinfo, whatever this machine is), before torch: the status says so, and float32
    matmuls of the update's shapes agree with float64 to float32 rounding."""
    (tmp_path / "amd").write_text(AMD)
    script = f"""
import json, os
os.environ["{mkl_on_amd.ENV}"] = "0"
import sfw_rl
from sfw_rl import mkl_on_amd
mkl_on_amd._status = "not tried"
status = mkl_on_amd.enable({str(tmp_path / 'amd')!r}, setting="1")
import torch
torch.set_num_threads(1)
g = torch.Generator().manual_seed(0)
errs = []
for m, k, n in [(256, 256, 256), (256, 62, 256), (32, 256, 1), (1000, 300, 77)]:
    a, b = torch.randn(m, k, generator=g), torch.randn(k, n, generator=g)
    exact = a.double() @ b.double()
    errs.append(float(((a @ b).double() - exact).abs().max() / exact.abs().max()))
x = torch.randn(2, 256, 256, generator=g)
errs.append(float((torch.bmm(x, x.transpose(1, 2)).double() - x.double() @ x.double().transpose(1, 2)).abs().max()
             / (x.double() @ x.double().transpose(1, 2)).abs().max()))
print(json.dumps({{"status": status, "errs": errs, "again": mkl_on_amd.enable()}}))
"""
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["status"] == "enabled" and out["again"] == "enabled"
    assert max(out["errs"]) < 1e-5, out["errs"]
    assert len(list((tmp_path / "cache" / "sfw_rl").glob("mkl_intel_cpu_true-*.so"))) == 1


def test_bench_reports_carry_it():
    from sfw_rl.bench.common import machine

    assert machine()["mkl_on_amd"] == mkl_on_amd.status()


def test_a_script_that_imports_torch_first_is_warned_on_amd():
    """torch first: too late for MKL's vector kernels, and a script's author is told so (on an AMD CPU; on
    others there is nothing to miss, and nothing is said). sfw_rl first: no warning."""
    env = {k: v for k, v in os.environ.items() if k != mkl_on_amd.ENV}
    runs = {order: subprocess.run([sys.executable, "-c", f"import {order}"], capture_output=True, text=True,
                                  env=env, timeout=120)
            for order in ("torch, sfw_rl", "sfw_rl, torch")}
    assert all(r.returncode == 0 for r in runs.values()), {k: r.stderr for k, r in runs.items()}
    warned = "torch was imported before sfw_rl, so Intel MKL runs its generic kernels" in runs["torch, sfw_rl"].stderr
    assert warned == mkl_on_amd.is_amd()
    assert "Import sfw_rl before torch" not in runs["sfw_rl, torch"].stderr
