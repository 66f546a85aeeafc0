"""Shared fixtures: small worlds built in code, so tests never depend on map files changing."""

import sfw_rl  # noqa: F401, I001 -- before torch: lets MKL use its vector kernels on AMD (sfw_rl/mkl_on_amd.py)
import pytest
import torch

from sfw_rl.sim.world import parse_world

torch.set_num_threads(1)  # small tensors: threads cost more than they give, and stall under load


def room_world(size: float = 10.0, scenarios: dict | None = None, **extra) -> dict:
    """A closed square room [0, size]^2 as a world mapping."""
    s = size
    data = {
        "name": "room",
        "bounds": [0.0, 0.0, s, s],
        "walls": [{"points": [[0, 0], [s, 0], [s, s], [0, s]], "closed": True}],
        "scenarios": scenarios or {
            "empty": {"robot": {"start": [1.0, s / 2, 0.0], "goal": [s - 1.0, s / 2]}},
        },
    }
    data.update(extra)
    return data


@pytest.fixture
def room():
    return parse_world(room_world(), source="room.yaml")


HYPOTHESIS_SEED = 20261215  # the fixed seed of local runs (override: pytest --hypothesis-seed=N)


def _hypothesis_profiles() -> None:
    """Property tests draw the same examples on every run, so a failure seen once is seen again: in CI
    (``CI`` set) hypothesis is derandomised (examples derived from each test's name, no database);
    locally a fixed seed is used (see :func:`pytest_configure`). ``HYPOTHESIS_PROFILE=explore`` draws fresh
    examples on purpose (no fixed seed)."""
    import os

    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
    settings.register_profile("dev", print_blob=True)
    settings.register_profile("explore", print_blob=True)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


_hypothesis_profiles()


@pytest.hookimpl(tryfirst=True)  # before hypothesis' own pytest_configure reads the seed option
def pytest_configure(config):
    import os

    _session_scenario_cache(config)
    if os.environ.get("CI") or os.environ.get("HYPOTHESIS_PROFILE") == "explore":
        return
    if getattr(config.option, "hypothesis_seed", "unset") is None:
        config.option.hypothesis_seed = HYPOTHESIS_SEED


def _session_scenario_cache(config) -> None:
    """Generated scenario sets (sfw_rl/worlds/scenario_cache.py) go to a folder of this test session's own,
    shared by its xdist workers and the apps the tests start, and removed at the end: a run never reads a
    set an earlier run (or the user's trainings) left behind."""
    import os
    import tempfile

    if hasattr(config, "workerinput"):  # an xdist worker: the controller has set it already
        return
    path = tempfile.mkdtemp(prefix="sfw_rl-test-scenarios-")
    os.environ["SFW_RL_CACHE_DIR"] = path
    config._sfw_rl_scenario_cache = path


def pytest_unconfigure(config):
    import shutil

    path = getattr(config, "_sfw_rl_scenario_cache", None)
    if path:
        shutil.rmtree(path, ignore_errors=True)
