"""Checkpoint files: the payload on disk, safe loading, and one-line errors for bad files."""

from __future__ import annotations

import os

import pytest
import torch

from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint, save_checkpoint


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


def _expected_unreadable(path) -> str:
    """The message for a file torch.load refuses, built from torch.load's own exception."""
    try:
        torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - whatever torch raises is what the message must name
        return f"{path}: corrupt or unreadable checkpoint ({type(e).__name__}: {str(e).splitlines()[0][:120]})"
    raise AssertionError("torch.load accepted the file")


def test_code_in_a_checkpoint_is_never_unpickled(tmp_path):
    torch.save({"state": {"evil": NotAllowed()}, "config": "", "frames": 0, "format": 1}, tmp_path / "latest.pt")
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(tmp_path)
    want = _expected_unreadable(tmp_path / "latest.pt")
    assert len(want) > len(f"{tmp_path / 'latest.pt'}: corrupt or unreadable checkpoint ()") + 120  # truncated
    assert str(err.value) == want and "\n" not in want and "NoneType" not in want


def test_corrupt_file_error_names_the_file_and_the_cause(tmp_path):
    (tmp_path / "latest.pt").write_bytes(b"\x00garbage" * 50)
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(tmp_path)
    assert str(err.value) == _expected_unreadable(tmp_path / "latest.pt")
    assert str(err.value).startswith(f"{tmp_path / 'latest.pt'}: corrupt or unreadable checkpoint (")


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
