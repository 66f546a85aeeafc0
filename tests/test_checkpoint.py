"""Checkpoint files: the payload on disk, safe loading, and one-line errors for bad files."""

from __future__ import annotations

import os
import re
import zipfile

import pytest
import torch
from omegaconf import OmegaConf

from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from sfw_rl.runs.hydra_callbacks import KeepOldRunFolder
from sfw_rl.runs.run_folder import refuse_overwrite


class NotAllowed:
    """A class outside torch's weights-only allow list: loading it would run arbitrary pickle code."""


def test_payload_on_disk_and_what_loading_returns(tmp_path):
    state = {"actor": {"w": torch.arange(3.0)}, "frames_done": 7}
    path = save_checkpoint(tmp_path, state, "agent: {hidden: [4]}\n", frames=123)
    assert path == tmp_path / "latest.pt" and path.exists()
    assert not [p for p in os.listdir(tmp_path) if ".tmp." in p]  # the temporary file was renamed into place
    raw = torch.load(path, weights_only=True)
    assert set(raw) == {"state", "config", "frames", "format"}
    assert raw["frames"] == 123 and raw["format"] == 1 and raw["config"] == "agent: {hidden: [4]}\n"
    for where in (tmp_path, path):
        loaded = load_checkpoint(where)
        assert set(loaded) == {"actor", "frames_done", "_config", "_path", "_frames"}
        assert torch.equal(loaded["actor"]["w"], torch.arange(3.0)) and loaded["frames_done"] == 7
        assert loaded["_config"] == "agent: {hidden: [4]}\n"
        assert loaded["_path"] == str(path) and loaded["_frames"] == 123


def test_a_second_save_replaces_the_first(tmp_path):
    save_checkpoint(tmp_path, {"x": 1}, "", frames=1)
    save_checkpoint(tmp_path, {"x": 2}, "", frames=2)
    assert load_checkpoint(tmp_path)["x"] == 2
    assert torch.load(tmp_path / "latest.pt", weights_only=True)["frames"] == 2


def test_a_payload_without_config_loads_with_an_empty_config(tmp_path):
    torch.save({"state": {"x": 1}, "frames": 0, "format": 1}, tmp_path / "latest.pt")
    assert load_checkpoint(tmp_path) == {"x": 1, "_config": "", "_path": str(tmp_path / "latest.pt"), "_frames": 0}


def test_code_in_a_checkpoint_is_never_unpickled(tmp_path):
    torch.save({"state": {"evil": NotAllowed()}, "config": "", "frames": 0, "format": 1}, tmp_path / "latest.pt")
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(tmp_path)
    # torch's paragraph about weights_only, in a few words
    assert str(err.value) == (f"{tmp_path / 'latest.pt'}: corrupt or unreadable checkpoint "
                              "(UnpicklingError: not a weights-only torch file)")


@pytest.mark.parametrize(("content", "why"), [
    (b"", "an empty file"),  # torch.load raises an EOFError with no message for it
    (b"\x00garbage" * 50, "cut short, or not a torch file"),
    (None, "cut short, or not a torch file"),  # a real checkpoint's first 1000 bytes
])
def test_corrupt_file_error_names_the_file_and_the_cause(tmp_path, content, why):
    if content is None:
        save_checkpoint(tmp_path, {"x": torch.zeros(1000)}, "", frames=1)
        content = (tmp_path / "latest.pt").read_bytes()[:1000]
    (tmp_path / "latest.pt").write_bytes(content)
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(tmp_path)
    assert str(err.value) == f"{tmp_path / 'latest.pt'}: corrupt or unreadable checkpoint ({why})"


def test_a_zip_that_torch_cannot_read_names_torch_s_reason(tmp_path):
    with zipfile.ZipFile(tmp_path / "latest.pt", "w") as z:
        z.writestr("hello.txt", "not a tensor archive")
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(tmp_path)
    try:
        torch.load(tmp_path / "latest.pt", weights_only=True)
    except Exception as e:  # noqa: BLE001 - whatever torch raises is what the message must name
        first = str(e).splitlines()[0][:120]
        want = f"{tmp_path / 'latest.pt'}: corrupt or unreadable checkpoint ({type(e).__name__}: {first})"
        assert str(err.value) == want
    else:
        raise AssertionError("torch.load accepted the file")


@pytest.mark.parametrize("payload", [
    [1, 2, 3],  # not a dict
    {"state": {}, "format": 2},  # another format
    {"state": {}},  # no format
    {"format": 1, "config": ""},  # no state
])
def test_foreign_files_are_refused(tmp_path, payload):
    torch.save(payload, tmp_path / "latest.pt")
    with pytest.raises(CheckpointError, match=r"latest\.pt: not an sfw_rl checkpoint \(missing format/state\)$"):
        load_checkpoint(tmp_path)


def test_missing_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match=r"latest\.pt: no checkpoint found$"):
        load_checkpoint(tmp_path)
    with pytest.raises(CheckpointError, match=r"nothing\.pt: no checkpoint found$"):
        load_checkpoint(tmp_path / "nothing.pt")


def test_a_new_run_is_refused_in_a_folder_that_holds_a_run(tmp_path):
    """``refuse_overwrite``: a folder with a latest.pt or a best.pt is refused, naming the file it holds,
    unless ``resume`` names that run (the folder, its checkpoints/ or its latest.pt); anything else passes."""
    run = tmp_path / "run"
    refuse_overwrite(run, None)  # no folder yet
    (run / "checkpoints").mkdir(parents=True)
    refuse_overwrite(run, None)  # a folder with nothing in checkpoints/
    save_checkpoint(run / "checkpoints", {"actor": {}}, "", frames=1, name="best.pt")
    with pytest.raises(CheckpointError, match=r"already holds a run \(best\.pt\); continue it with resume="):
        refuse_overwrite(run, None)
    save_checkpoint(run / "checkpoints", {"agent": {}}, "", frames=1)
    with pytest.raises(CheckpointError, match=rf"^{run}: already holds a run \(latest\.pt\)"):
        refuse_overwrite(run, None)
    other = tmp_path / "other"
    save_checkpoint(other / "checkpoints", {"agent": {}}, "", frames=1)
    with pytest.raises(CheckpointError):
        refuse_overwrite(run, str(other))  # resuming another run does not make this folder free
    for resume in (run, run / "checkpoints", run / "checkpoints" / "latest.pt"):
        refuse_overwrite(run, str(resume))


def test_the_run_start_callback_keeps_hydra_out_of_an_old_run(tmp_path):
    """Where the app will refuse the folder, the callback sets ``hydra.output_subdir`` to None (Hydra then
    writes no ``.hydra/``); a new folder or a resume in place keeps Hydra's default."""
    run = tmp_path / "run"

    def subdir_after(resume):
        cfg = OmegaConf.create({"resume": resume, "hydra": {"run": {"dir": str(run)}, "output_subdir": ".hydra"}})
        OmegaConf.set_readonly(cfg.hydra, True)  # as Hydra hands it over
        KeepOldRunFolder().on_run_start(config=cfg)
        return cfg.hydra.output_subdir

    assert subdir_after(None) == ".hydra"  # nothing there yet
    save_checkpoint(run / "checkpoints", {"agent": {}}, "", frames=1)
    assert subdir_after(None) is None
    assert subdir_after(str(tmp_path / "missing")) is None  # a bad resume= there: refused too
    assert subdir_after(str(run)) == ".hydra"  # in place, the run's first .hydra/ not written yet
    (run / ".hydra").mkdir()
    (run / ".hydra" / "config.yaml").write_text("seed: 0\n")
    # in place once the run has its .hydra/: each resume's config beside the first, which stays as it was
    assert re.fullmatch(r"\.hydra/resumed/\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d", subdir_after(str(run)))


def test_an_evaluation_is_refused_in_a_folder_that_holds_a_report_or_a_run(tmp_path):
    """``refuse_report_overwrite`` and its run-start callback: an old evaluation's runs.csv / summary.json /
    table.md, or a training run's checkpoints/, make the folder off limits (no .hydra/ written into it)."""
    from sfw_rl.runs.hydra_callbacks import KeepOldReportFolder
    from sfw_rl.runs.run_folder import refuse_report_overwrite

    folder = tmp_path / "eval"

    def subdir_after():
        cfg = OmegaConf.create({"hydra": {"run": {"dir": str(folder)}, "output_subdir": ".hydra"}})
        OmegaConf.set_readonly(cfg.hydra, True)
        KeepOldReportFolder().on_run_start(config=cfg)
        return cfg.hydra.output_subdir

    refuse_report_overwrite(folder)  # no folder yet
    folder.mkdir()
    (folder / ".hydra").mkdir()
    refuse_report_overwrite(folder)  # Hydra's own files only
    assert subdir_after() == ".hydra"
    for name in ("table.md", "runs.csv", "summary.json"):
        (folder / name).write_text("x")
        with pytest.raises(CheckpointError, match=rf"^{re.escape(str(folder))}: already holds an evaluation "
                                                  rf"\({name}\); choose another hydra.run.dir$"):
            refuse_report_overwrite(folder)
        assert subdir_after() is None
        (folder / name).unlink()
    (folder / "checkpoints").mkdir()
    with pytest.raises(CheckpointError, match=r"already holds a training run \(checkpoints\)"):
        refuse_report_overwrite(folder)


def test_discard_run_dir_takes_a_loggers_empty_tree_but_no_file(tmp_path):
    from sfw_rl.runs.run_folder import discard_run_dir, note_run_folder

    mine = tmp_path / "mine"  # a folder of the user's with empty folders of its own: never removed
    (mine / "data" / "raw").mkdir(parents=True)
    (mine / ".hydra").mkdir()
    discard_run_dir(mine)
    assert (mine / "data" / "raw").is_dir()
    there = tmp_path / "there"  # a folder that was there before the run (noted at run start): kept as it is
    (there / "logs").mkdir(parents=True)
    note_run_folder(there)
    (there / ".hydra").mkdir()
    discard_run_dir(there)
    assert (there / ".hydra").is_dir()
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    (run / "logs" / "sfw_sac" / "scalars").mkdir(parents=True)
    (run / "train.log").write_text("nothing to do\n")
    discard_run_dir(run)
    assert not run.exists()
    (run / "logs" / "sfw_sac").mkdir(parents=True)
    (run / "logs" / "sfw_sac" / "a.csv").write_text("1,2\n")  # a logged value: the folder is a run's
    discard_run_dir(run)
    assert (run / "logs" / "sfw_sac" / "a.csv").exists()


def test_a_sweep_into_an_earlier_sweeps_folder_is_refused_before_hydra_writes(tmp_path, capsys):
    """Hydra calls no run-start callback for a sweep and rewrites its jobs' .hydra/ first: the multirun-start
    callbacks of both apps refuse a sweep folder whose jobs hold reports or runs, in one line, exit 2."""
    from sfw_rl.runs.hydra_callbacks import KeepOldReportFolder

    sweep = tmp_path / "sw"
    cfg = OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep)}}})
    KeepOldRunFolder().on_multirun_start(config=cfg)  # no folder yet
    (sweep / "0" / ".hydra").mkdir(parents=True)
    KeepOldReportFolder().on_multirun_start(config=cfg)  # a job folder with Hydra's files only
    (sweep / "0" / "summary.json").write_text("{}")
    for callback in (KeepOldRunFolder(), KeepOldReportFolder()):
        with pytest.raises(SystemExit) as stop:
            callback.on_multirun_start(config=cfg)
        assert stop.value.code == 2
        assert capsys.readouterr().err == (f"error: {sweep}: holds an earlier sweep (e.g. 0/); choose another "
                                           "hydra.sweep.dir (nothing was written)\n")
