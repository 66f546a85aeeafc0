"""Bad input gets one line naming the file and field, before any work, and loses nothing already written.

World files with entries of the wrong kind, out-of-range or NaN settings in every config group, a goal
walled off from its start, ``resume=`` given an actor-only ``best.pt``, and a new training pointed at the
folder of an old one (which must survive untouched)."""

from __future__ import annotations

import copy
import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from omegaconf.errors import MissingMandatoryValue

from sfw_rl.config import register, user_message, validate_train
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.path import PathError
from sfw_rl.sim.simulator import Simulator, check_world_scenarios_reachable
from sfw_rl.sim.world import WorldError, load_world, parse_world

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), HYDRA_FULL_ERROR="0")
DEFAULT = yaml.safe_load((ROOT / "worlds" / "default.yaml").read_text())


def _with(change) -> dict:
    data = copy.deepcopy(DEFAULT)
    change(data)
    return data


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d["scenarios"].__setitem__("a", None), "scenarios.a: expected a mapping, got nothing (null)"),
    (lambda d: d["obstacles"].append({"box": None}), "obstacles[1].box: expected a mapping, got nothing (null)"),
    (lambda d: d["walls"].append(5), "walls[3]: expected a mapping, got int 5"),
    (lambda d: d["scenarios"].__setitem__("b", 7), "scenarios.b: expected a mapping, got int 7"),
    (lambda d: d["scenarios"]["crossing"]["pedestrians"].append([[6, 6]]),
     "scenarios.crossing.pedestrians[1]: expected a mapping, got list [[6, 6]]"),
    (lambda d: d["scenarios"]["crossing"]["pedestrians"].append("foo"),
     "scenarios.crossing.pedestrians[1]: expected a mapping, got str 'foo'"),
    (lambda d: d["scenarios"]["crossing"].__setitem__("randomisation", [1, 2]),
     "scenarios.crossing.randomisation: expected a mapping, got list [1, 2]"),
    (lambda d: d["scenarios"]["crossing"].__setitem__("robot", None),
     "scenarios.crossing.robot: expected a mapping, got nothing (null)"),
])
def test_a_world_entry_that_is_not_a_mapping_is_named(change, message):
    with pytest.raises(WorldError) as err:
        parse_world(_with(change), source="w.yaml")
    assert str(err.value) == f"w.yaml: {message}"


def test_a_point_in_a_wall_prints_plain_numbers():
    data = _with(lambda d: d["scenarios"]["crossing"]["robot"].__setitem__("start", [0.1, 1.2, 0.0]))
    with pytest.raises(WorldError) as err:
        parse_world(data, source="w.yaml")
    assert "(0.1, 1.2) lies inside a wall" in str(err.value) and "np." not in str(err.value)


def test_a_binary_world_file_is_refused(tmp_path):
    (tmp_path / "w.yaml").write_bytes(bytes(range(256)) * 2)
    with pytest.raises(WorldError) as err:
        load_world(tmp_path / "w.yaml")
    assert str(err.value) == f"{tmp_path / 'w.yaml'}: <yaml>: not a text file (not UTF-8)"


WALLED = {  # a full-height wall at x = 12 parts the start from the goal (both free, both inside the bounds)
    "name": "walled", "bounds": [0, 0, 14, 8],
    "walls": [{"points": [[0, 0], [14, 0], [14, 8], [0, 8]], "closed": True},
              {"points": [[12, 0], [12, 8]]}],
    "scenarios": {"cut_off": {"robot": {"start": [1.0, 4.0, 0.0], "goal": [13.0, 4.0]}}},
}
BOX = {  # a 3 x 3 m room: no route of the generator's 4 m minimum fits
    "name": "box", "bounds": [0, 0, 3, 3], "walls": [{"points": [[0, 0], [3, 0], [3, 3], [0, 3]], "closed": True}],
    "scenarios": {"across": {"robot": {"start": [0.5, 0.5, 0.0], "goal": [2.5, 2.5]}}},
}


def test_a_walled_off_goal_names_its_scenario():
    sim = Simulator(parse_world(copy.deepcopy(WALLED), source="walled.yaml"), SimConfig(), batch_size=1)
    with pytest.raises(PathError) as err:
        sim.reset()
    assert str(err.value) == ("scenario 'cut_off': global path: no collision-free path from (1.0, 4.0) "
                              "to (13.0, 4.0)")


def test_a_walled_off_goal_of_a_world_file_is_found_before_any_reset(tmp_path):
    (tmp_path / "walled.yaml").write_text(yaml.safe_dump(WALLED))
    world = load_world(tmp_path / "walled.yaml")
    with pytest.raises(PathError) as err:
        check_world_scenarios_reachable(world, None, SimConfig())
    assert str(err.value) == (f"{tmp_path / 'walled.yaml'}: scenarios.cut_off: global path: no collision-free "
                              "path from (1.0, 4.0) to (13.0, 4.0)")
    check_world_scenarios_reachable(load_world("default"), None, SimConfig())  # every shipped world passes
    check_world_scenarios_reachable(load_world("paper_train"), None, SimConfig())
    check_world_scenarios_reachable(load_world("paper_test"), None, SimConfig())


def config(*overrides: str):
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return OmegaConf.to_object(compose("train", overrides=["+experiment=smoke", *overrides]))


@pytest.mark.parametrize(("override", "message"), [
    ("sim.dt=nan", "sim.dt: must be > 0 and finite, got nan"),
    ("sim.lidar.sectors=0", "sim.lidar.beams / sim.lidar.sectors: must be >= 1, got 360 / 0"),
    ("sim.lidar.beams=0", "sim.lidar.beams / sim.lidar.sectors: must be >= 1, got 0 / 36"),
    ("sim.robot.radius=nan", "sim.robot.radius: must be > 0 and finite, got nan"),
    ("sim.map_resolution=0", "sim.map_resolution: must be > 0 and finite, got 0.0"),
    ("sim.lidar.noise_std=nan", "sim.lidar: max_range must be > 0 and noise_std >= 0, got 3.0 / nan"),
    ("env.agent_period=nan", "env.agent_period: must be > 0 and finite, got nan"),
    ("env.people_observed=-1", "env.people_observed: must be >= 0, got -1"),
    ("env.people_range=0", "env.people_range: must be > 0 and finite, got 0.0"),
    ("reward.c_d=nan", "reward.c_d: must be a finite number, got nan"),
    ("reward.collision=-inf", "reward.collision: must be a finite number, got -inf"),
    ("reward.proximity_cap=0", "reward.proximity_cap: must be > 0, got 0.0"),
    ("agent.lr=nan", "agent.lr: must be > 0 and finite, got nan"),
    ("agent.tau=5", "agent.tau: must lie in (0, 1], got 5.0"),
    ("agent.warmup_frames=-1", "agent.warmup_frames: must be >= 0, got -1"),
    ("agent.random_decay_frames=0", "agent.random_decay_frames: must be > 0, got 0.0"),
    ("collector.kind=multi_sync collector.workers=0", "collector.workers: collector.kind=multi_sync needs >= 1 "
                                                      "worker, got 0"),
    ("evaluation.every_frames=-5", "evaluation.every_frames / evaluation.max_agent_steps: must be > 0 / >= 0, "
                                   "got -5 / 30"),
    ("record.max_episodes=-1", "record.max_episodes: must be >= 0, got -1"),
    ("threads=-1", "threads: must be >= 0 (0: torch's default), got -1"),
    ("learner_threads=-3", "learner_threads: must be >= 0 (0: torch's default), got -3"),
    ("device=gpu", "device: 'gpu' is not a torch device (cpu, cuda, cuda:1, ...)"),
    ("device=meta", "device: 'meta': this project runs on cpu or cuda"),
])
def test_out_of_range_settings_are_refused_in_one_line(override, message):
    with pytest.raises(ValueError) as err:
        validate_train(config(*override.split()))
    assert str(err.value) == message


def test_settings_that_may_be_unbounded_stay_accepted():
    validate_train(config("reward.person_range=inf", "reward.social_cap=inf", "agent.random_decay_frames=inf"))


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")
def test_cuda_on_a_machine_without_one_is_refused():
    with pytest.raises(ValueError, match=r"^device: 'cuda' asked for, but this torch sees no CUDA device$"):
        validate_train(config("device=cuda"))


def test_an_unknown_plot_episode_is_refused_before_any_episode_runs(tmp_path):
    from sfw_rl.evaluate import main_impl

    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = OmegaConf.to_object(compose("evaluate", overrides=["plot_episodes=[crossing,nope]"]))
    cfg.validate()
    with pytest.raises(ValueError) as err:
        main_impl(cfg, tmp_path)
    assert str(err.value) == ("plot_episodes: 'nope' is not an evaluated episode (these are: crossing, passing, "
                              "overtaking, to_north); name evaluated ones, or plot_episodes=[] for none")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(("overrides", "message"), [
    ({"num_scenarios": -1}, "scenario.num_scenarios: must be >= 0, got -1"),
    ({"num_scenarios": 0, "include_world_scenarios": False, "generator": {"holdout": []}},
     "scenario.num_scenarios: 0 generated and no scenario of default included (scenario.include_world_scenarios"
     "=false, or all held out): an empty set"),
    ({"source": "crowd", "num_scenarios": 0}, "scenario.num_scenarios: a crowd set needs >= 1 scenario, got 0"),
])
def test_an_empty_or_negative_scenario_set_names_the_count(overrides, message):
    from sfw_rl.worlds.generator import resolve_scenarios

    with pytest.raises(ValueError) as err:
        resolve_scenarios({"world": "default", **overrides})
    assert str(err.value) == message


def test_user_message_is_one_line_without_key_error_quotes():
    assert user_message(KeyError("w.yaml: no scenario 'nope'")) == "w.yaml: no scenario 'nope'"
    assert user_message(ValueError("first\nsecond")) == "first"
    assert user_message(EOFError()) == "EOFError"
    missing = MissingMandatoryValue("Structured config of type `EpisodeRef` has missing mandatory value: scenario")
    missing.full_key = "scenario.episodes[0].scenario"
    assert user_message(missing) == ("scenario.episodes[0].scenario: Structured config of type `EpisodeRef` has "
                                     "missing mandatory value: scenario")


def _run(tmp_path: Path, app: str, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", app, *overrides], cwd=tmp_path, env=ENV, capture_output=True,
                          text=True, timeout=240)


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.integration
def test_a_new_run_never_overwrites_an_old_one(tmp_path):
    """``hydra.run.dir`` set to an old run's folder: refused, every file of the old run unchanged (Hydra's
    own ``.hydra/`` too: the run-start callback keeps Hydra from writing it); resuming it in place still
    works."""
    run = tmp_path / "old"
    small = ["+experiment=smoke", "collector.total_frames=64", "evaluation.baseline=false",
             "evaluation.at_start=false", "logger=none", f"hydra.run.dir={run}"]
    first = _run(tmp_path, "sfw_rl.train", *small)
    assert first.returncode == 0, first.stderr[-2000:]
    before = _digests(run)
    assert ".hydra/config.yaml" in before
    again = _run(tmp_path, "sfw_rl.train", *small, "seed=5")
    assert again.returncode == 2
    assert again.stderr.strip().splitlines()[-1] == (
        f"config error: {run}: already holds a run (latest.pt); continue it with resume={run}, or choose "
        "another hydra.run.dir")
    assert _digests(run) == before
    # resume= an actor-only best.pt: refused, naming what it holds; a new folder is left behind for neither
    new = tmp_path / "new"
    best = _run(tmp_path, "sfw_rl.train", "+experiment=smoke", f"resume={run / 'checkpoints' / 'best.pt'}",
                f"hydra.run.dir={new}")
    assert best.returncode == 2 and not new.exists()
    assert best.stderr.strip().splitlines()[-1] == (
        f"config error: {run / 'checkpoints' / 'best.pt'}: holds only an actor (a best.pt); resume= needs a run "
        "folder or its checkpoints/latest.pt")
    # the same folder resumed in place is allowed (nothing left to do at 64 frames)
    resumed = _run(tmp_path, "sfw_rl.train", *small, f"resume={run}")
    assert resumed.returncode == 0 and "nothing to do" in resumed.stdout, resumed.stderr[-2000:]
    assert "warning" not in resumed.stderr  # the run's own overrides: nothing differs
    # ... and so into a new folder, which is then not left behind (nor a copy of the replay buffer in it)
    noop = tmp_path / "noop"
    moved = _run(tmp_path, "sfw_rl.train", "+experiment=smoke", "collector.total_frames=64", f"resume={run}",
                 f"hydra.run.dir={noop}")
    assert moved.returncode == 0 and "nothing to do" in moved.stdout and not noop.exists(), moved.stderr[-2000:]
    assert "warning" not in moved.stderr  # other settings, but a finished run: nothing goes on under them
    # resumed in place without its experiment: refused, naming the settings that differ; the run's first
    # .hydra/ and its checkpoints unchanged (the refused resume's config lies under .hydra/resumed/)
    bare = _run(tmp_path, "sfw_rl.train", f"resume={run}", f"hydra.run.dir={run}")
    assert bare.returncode == 2
    line = bare.stderr.strip().splitlines()[-1]
    assert line.startswith(f"checkpoint error: {run / 'checkpoints' / 'latest.pt'}: does not match this model/config "
                           "(these settings differ from the checkpoint's: agent.hidden: [64, 64] in the checkpoint, "
                           "[256, 256] now; agent.batch_size: 32 in the checkpoint, 256 now;"), line  # shape first
    after = _digests(run)
    assert {k: v for k, v in after.items() if k in before and k != "train.log"} == \
        {k: v for k, v in before.items() if k != "train.log"}
    assert any(k.startswith(".hydra/resumed/") and k.endswith("config.yaml") for k in after)
    # a run stopped during its last batch checkpoints at total_frames without its summary.json: resuming it
    # finishes it (the final evaluation, checkpoint and summary) instead of "nothing to do" for ever
    (run / "summary.json").unlink()
    finish = _run(tmp_path, "sfw_rl.train", *small, f"resume={run}")
    assert finish.returncode == 0 and "finishing: 64 frames already trained" in finish.stdout, finish.stderr[-2000:]
    assert json.loads((run / "summary.json").read_text())["frames"] == 64
    assert "warning" not in finish.stderr
    # resumed for more frames under other settings: it trains, and names what it changes (not the threads or
    # the planner's row groups, which change only how it runs)
    longer = [o for o in small if not o.startswith("collector.total_frames")]
    more = _run(tmp_path, "sfw_rl.train", *longer, "collector.total_frames=128", "reward.c_s=1.0", "threads=1",
                "planner.group_rows=0", f"resume={run}")
    assert more.returncode == 0, more.stderr[-2000:]
    assert ("with settings that differ from the run's: reward.c_s: 2.5 in the checkpoint, 1.0 now; "
            "collector.total_frames: 64 in the checkpoint, 128 now. The run goes on with this command's") in more.stderr


@pytest.mark.integration
def test_setup_errors_of_train_and_evaluate_are_one_line(tmp_path):
    """What only building the run can find (a missing world, an episode with no scenario, a walled-off
    goal): one line, exit 2, no half run folder left behind."""
    out = tmp_path / "run"
    r = _run(tmp_path, "sfw_rl.train", "+experiment=smoke", "scenario.world=nonexistent", f"hydra.run.dir={out}")
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.strip().splitlines()[-1].startswith("config error: nonexistent: no such world file")
    r = _run(tmp_path, "sfw_rl.train", "+experiment=smoke", "evaluation.episodes=[{world:default,scenario:nope}]",
             f"hydra.run.dir={out}")
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.strip().splitlines()[-1].startswith("config error: ") and "no scenario 'nope'" in r.stderr
    assert "\"" not in r.stderr.strip().splitlines()[-1]  # a KeyError's message, not its repr
    r = _run(tmp_path, "sfw_rl.evaluate", "scenario.episodes=[{world:default}]", f"hydra.run.dir={out}")
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.strip().splitlines()[-1] == ("evaluate: scenario.episodes[0].scenario: Structured config of "
                                                 "type `EpisodeRef` has missing mandatory value: scenario")
    (tmp_path / "walled.yaml").write_text(yaml.safe_dump(WALLED))
    r = _run(tmp_path, "sfw_rl.evaluate", f"scenario.world={tmp_path / 'walled.yaml'}", "plots=false",
             f"hydra.run.dir={out}")
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.strip().splitlines()[-1] == (f"evaluate: {tmp_path / 'walled.yaml'}: scenarios.cut_off: global "
                                                 "path: no collision-free path from (1.0, 4.0) to (13.0, 4.0)")
    r = _run(tmp_path, "sfw_rl.train", "+experiment=smoke", "scenario.source=named",
             f"scenario.world={tmp_path / 'walled.yaml'}", "evaluation.scenario.source=named",
             "evaluation.scenario.world=default", f"hydra.run.dir={tmp_path / 'run2'}")
    assert r.returncode == 2 and not (tmp_path / "run2").exists()
    assert r.stderr.strip().splitlines()[-1] == (f"config error: {tmp_path / 'walled.yaml'}: scenarios.cut_off: "
                                                 "global path: no collision-free path from (1.0, 4.0) to (13.0, 4.0)")
    # a world too small for the generator's path lengths: one line naming the limit, not a traceback
    (tmp_path / "box.yaml").write_text(yaml.safe_dump(BOX))
    r = _run(tmp_path, "sfw_rl.evaluate", "scenario=validation", f"scenario.world={tmp_path / 'box.yaml'}",
             "scenario.generator.holdout=[]", "scenario.num_scenarios=2", "methods=[dwa]", f"hydra.run.dir={out}")
    assert r.returncode == 2 and not out.exists()
    assert re.fullmatch(r"evaluate: box: its longest roadmap route is \d\.\d m, shorter than scenario\.generator\."
                        r"min_path_length=4; lower it, or widen .*", r.stderr.strip().splitlines()[-1])


@pytest.mark.integration
def test_an_evaluation_never_overwrites_an_old_report(tmp_path):
    """``hydra.run.dir`` set to an old evaluation's folder: refused in one line, every file of it unchanged
    (its .hydra/ too, which tables re-tabulates from)."""
    out = tmp_path / "eval"
    args = ["scenario=crossing", "runs=1", "planner.compile=false", "plots=false", f"hydra.run.dir={out}"]
    first = _run(tmp_path, "sfw_rl.evaluate", *args)
    assert first.returncode == 0, first.stderr[-2000:]
    before = _digests(out)
    assert {".hydra/config.yaml", "runs.csv", "summary.json"} <= before.keys()
    again = _run(tmp_path, "sfw_rl.evaluate", *args[:-1], "scenario=passing", f"hydra.run.dir={out}")
    assert again.returncode == 2
    assert again.stderr.strip().splitlines()[-1] == (
        f"evaluate: {out}: already holds an evaluation (summary.json); choose another hydra.run.dir")
    assert {k: v for k, v in _digests(out).items() if k != "evaluate.log"} == \
        {k: v for k, v in before.items() if k != "evaluate.log"}


def test_a_key_added_with_plus_that_the_schema_lacks_is_refused():
    """Hydra refuses ``agent.lr_actr=1e-3`` and suggests ``+agent.lr_actr=1e-3``, which it accepts; the typed
    config would then carry an attribute nothing reads. Refused in one line with the closest known key, in
    the train, evaluate and export configs alike (nested and inside lists too)."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register, validate_train

    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = OmegaConf.to_object(compose("train", overrides=["+experiment=smoke", "+agent.lr_actr=1e-3"]))
        with pytest.raises(ValueError, match=r"^agent\.lr_actr: unknown key \(the config's schema has no such "
                                             r"setting, so nothing would read it\); did you mean agent\.lr\?$"):
            validate_train(cfg)
        cfg = OmegaConf.to_object(compose("train", overrides=["+experiment=smoke", "+evaluation.episodes.0.wrld=x"]))
        with pytest.raises(ValueError, match=r"^evaluation\.episodes\[0\]\.wrld: unknown key .*did you mean "
                                             r"evaluation\.episodes\[0\]\.world\?$"):
            validate_train(cfg)
        validate_train(OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default"])))
        ev = OmegaConf.to_object(compose("evaluate", overrides=["+runz=3"]))
        with pytest.raises(ValueError, match=r"^runz: unknown key .*did you mean runs\?$"):
            ev.validate()


def test_rows_that_do_not_split_over_the_collector_workers_are_refused():
    """env.batch_size=3 over 2 workers used to run 2 rows (1 each) without a word."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register, validate_train

    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        def cfg(*overrides: str):
            return OmegaConf.to_object(compose("train", overrides=["+experiment=smoke", *overrides]))

        with pytest.raises(ValueError, match=r"^env\.batch_size: 3 rows do not split evenly over collector\.workers=2 "
                                             r"\(each worker simulates batch_size / workers of them\); use a multiple "
                                             r"of 2, or collector=single$"):
            validate_train(cfg("env.batch_size=3"))
        validate_train(cfg("env.batch_size=3", "collector=single"))
        validate_train(cfg("env.batch_size=6", "collector.workers=3"))
