"""Generated scenario sets on disk (sfw_rl/worlds/scenario_cache.py): bit-exact round trips, a key that
changes with every input that shapes a set, and bad files or folders that never break a run."""

from __future__ import annotations

import json
import warnings
from dataclasses import replace

import pytest

from sfw_rl.sim.world import load_world
from sfw_rl.worlds import GeneratorConfig, ScenarioConfig, ScenarioGenerator, resolve_scenarios, scenario_cache
from sfw_rl.worlds.scenario_cache import scenario_from_json, scenario_to_json, set_key

CFG = ScenarioConfig(num_scenarios=12, seed=3, include_world_scenarios=False)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SFW_RL_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SFW_RL_SCENARIO_CACHE", raising=False)
    return tmp_path / "scenarios"


@pytest.fixture(scope="module")
def world():
    return load_world("paper_train")


def test_json_round_trip_is_exact(world):
    scenarios = ScenarioGenerator(world).sample(12, seed=3)
    assert any(s.pedestrians for s in scenarios)
    back = [scenario_from_json(json.loads(json.dumps(scenario_to_json(s)))) for s in scenarios]
    assert back == scenarios  # every float, tuple and field as generated


def test_second_resolve_reads_the_file_and_generates_nothing(cache, monkeypatch):
    first = resolve_scenarios(CFG)[0][1]
    (path,) = cache.glob("paper_train-12-3-*.json")

    def no_generation(*args, **kwargs):
        raise AssertionError("generated again")

    with monkeypatch.context() as m:
        m.setattr(ScenarioGenerator, "sample", no_generation)
        assert resolve_scenarios(CFG)[0][1] == first
    assert ScenarioGenerator(load_world("paper_train")).sample(12, seed=3) == first  # what the file holds is real
    assert path.is_file()


def test_key_follows_every_input(world):
    base = set_key(world, GeneratorConfig(), 0.35, 12, 3)
    assert set_key(load_world("paper_train"), GeneratorConfig(), 0.35, 12, 3) == base  # same inputs, same file
    changed = [set_key(world, GeneratorConfig(), 0.35, 12, 4), set_key(world, GeneratorConfig(), 0.35, 13, 3),
               set_key(world, GeneratorConfig(), 0.30, 12, 3),
               set_key(world, GeneratorConfig(max_people=5), 0.35, 12, 3),
               set_key(replace(world, segments=world.segments + 0.01), GeneratorConfig(), 0.35, 12, 3),
               set_key(load_world("paper_test"), GeneratorConfig(), 0.35, 12, 3)]
    assert len({base, *changed}) == 1 + len(changed)


def test_an_edit_to_the_generating_code_changes_the_key(world, monkeypatch, tmp_path):
    import shutil

    base = set_key(world, GeneratorConfig(), 0.35, 12, 3)
    package = scenario_cache._PACKAGE
    for d in scenario_cache._CODE_DIRS:  # a copy of the code with one comment added to the A* module
        shutil.copytree(package / d, tmp_path / d)
    (tmp_path / "sim" / "path.py").write_text((package / "sim" / "path.py").read_text() + "# edited\n")
    scenario_cache.code_fingerprint.cache_clear()
    try:
        with monkeypatch.context() as m:
            m.setattr(scenario_cache, "_PACKAGE", tmp_path)
            assert set_key(world, GeneratorConfig(), 0.35, 12, 3) != base
    finally:
        scenario_cache.code_fingerprint.cache_clear()
    assert set_key(world, GeneratorConfig(), 0.35, 12, 3) == base


def test_corrupt_file_is_generated_again_and_replaced(cache):
    first = resolve_scenarios(CFG)[0][1]
    (path,) = cache.glob("*.json")
    path.write_text('{"format": 1, "scenarios": [{"name": ')
    with pytest.warns(RuntimeWarning, match="unreadable cached scenario set"):
        again = resolve_scenarios(CFG)[0][1]
    assert again == first
    assert len(json.loads(path.read_text())["scenarios"]) == 12
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert resolve_scenarios(CFG)[0][1] == first


def test_switched_off_or_unwritable_cache_keeps_nothing_and_still_works(cache, monkeypatch, tmp_path):
    monkeypatch.setenv("SFW_RL_SCENARIO_CACHE", "0")
    first = resolve_scenarios(CFG)[0][1]
    assert not cache.exists()
    monkeypatch.delenv("SFW_RL_SCENARIO_CACHE")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("SFW_RL_CACHE_DIR", str(blocker))  # scenarios/ cannot be made under a file
    assert resolve_scenarios(CFG)[0][1] == first


def test_a_world_name_that_is_no_file_name_still_caches(cache):
    world = replace(load_world("default"), name="my/odd world")
    cfg = GeneratorConfig(holdout=[])
    made = scenario_cache.cached_scenarios(world, cfg, 0.35, 2, 0, lambda: ScenarioGenerator(world, cfg).sample(2, 0))
    (path,) = cache.glob("*.json")
    assert path.name.startswith("my_odd_world-2-0-")
    assert scenario_cache.cached_scenarios(world, cfg, 0.35, 2, 0, lambda: []) == made  # read back, not made


_RACER = """
import sys, time
from pathlib import Path
from sfw_rl.sim.world import load_world
from sfw_rl.worlds import GeneratorConfig
from sfw_rl.worlds.scenario_cache import cached_scenarios

world = load_world("default")
log = Path(sys.argv[1])

def generate():
    with log.open("a") as f:
        f.write("generated\\n")
    time.sleep(1.5)  # long enough for the other process to arrive while this one generates
    return list(world.scenarios.values())[:2]

ready = Path(sys.argv[2])
(ready / str(time.time_ns())).touch()
while len(list(ready.iterdir())) < 2:  # both ask at the same moment, once both have imported the project
    time.sleep(0.01)
got = cached_scenarios(world, GeneratorConfig(holdout=[]), 0.4, 2, 0, generate)
print([s.name for s in got])
"""


def test_processes_starting_together_generate_a_set_once(cache, tmp_path):
    """A second process that asks for a set while another generates it waits for the file and reads it."""
    import subprocess
    import sys

    log, ready = tmp_path / "generated.log", tmp_path / "ready"
    ready.mkdir()
    procs = [subprocess.Popen([sys.executable, "-c", _RACER, str(log), str(ready)], stdout=subprocess.PIPE,
                              text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert log.read_text().count("generated") == 1
    assert outs[0] == outs[1] and "[" in outs[0]
    assert len(list(cache.glob("default-2-0-*.json"))) == 1


def test_a_split_roadmap_is_said_again_when_the_set_is_read_back(cache, tmp_path, monkeypatch):
    """Finding that narrow doors split the generator's roadmap needs the roadmap, whose all-pairs table takes
    minutes on a large world; so the finding is kept with the set, and a set read back from disk says it
    without building the roadmap again."""
    import yaml

    from sfw_rl.worlds import generator

    rooms = {"name": "two_rooms", "bounds": [0, 0, 12, 6],
             "walls": [{"points": [[0, 0], [12, 0], [12, 6], [0, 6]], "closed": True},
                       {"points": [[6, 0], [6, 2.5]]}, {"points": [[6, 3.5], [6, 6]]}],  # a 1.0 m door
             "scenarios": {"door": {"robot": {"start": [2.0, 3.0, 0.0], "goal": [10.0, 3.0]}}}}
    path = tmp_path / "two_rooms.yaml"
    path.write_text(yaml.safe_dump(rooms))
    cfg = ScenarioConfig(world=str(path), num_scenarios=2, seed=1, include_world_scenarios=False,
                         generator=GeneratorConfig(holdout=[], min_path_length=2.0))
    made: list[str] = []
    first = resolve_scenarios(cfg, notes=made)[0][1]
    assert len(made) == 1 and made[0].startswith(f"{path}: scenario generator: draws in 50% of the free space")

    def no_roadmap(*args, **kwargs):
        raise AssertionError("the roadmap was built again")

    monkeypatch.setattr(generator, "_build_roadmap", no_roadmap)
    again: list[str] = []
    assert resolve_scenarios(cfg, notes=again)[0][1] == first  # a fresh World: nothing held in memory
    assert again == made
    moved = tmp_path / "elsewhere" / "two_rooms.yaml"  # the same world from another file: the same set,
    moved.parent.mkdir()  # and its note names the file it was loaded from now
    moved.write_text(path.read_text())
    there: list[str] = []
    resolve_scenarios(replace(cfg, world=str(moved)), notes=there)
    assert there == [made[0].replace(str(path), str(moved), 1)]
    fine: list[str] = []
    monkeypatch.undo()
    monkeypatch.setenv("SFW_RL_CACHE_DIR", str(tmp_path))
    resolve_scenarios(CFG, notes=fine)
    assert fine == []  # the paper's training world: one connected roadmap
