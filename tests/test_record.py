"""Episode recording: lossless MCAP round trip, files cut short by a kill, Rerun output, the view CLI."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from sfw_rl import view
from sfw_rl.record import (
    EpisodeRecord,
    McapEpisodeWriter,
    RecordingError,
    StepRecord,
    read_episode,
    write_episode,
)
from sfw_rl.record.mcap_writer import _exact
from sfw_rl.record.rerun_writer import mcap_to_rrd, write_rrd
from sfw_rl.record.schemas import SCHEMAS, TOPICS
from sfw_rl.testing.episodes import synthetic_episode

STEP_ARRAYS = (
    "t",
    "step",
    "robot_pose",
    "robot_vel",
    "cmd",
    "people_pos",
    "people_vel",
    "people_mask",
    "lidar_ranges",
    "weights",
    "cost_terms",
    "candidates",
    "candidate_costs",
    "waypoint",
)


def assert_same_steps(got: EpisodeRecord, want: EpisodeRecord, n: int) -> None:
    """The first ``n`` steps of ``want`` equal ``got`` (float32 tolerance; inf where inf)."""
    for name in STEP_ARRAYS:
        np.testing.assert_allclose(
            getattr(got, name), getattr(want, name)[:n], atol=1e-6, rtol=0, err_msg=name
        )
    assert set(got.rewards) == set(want.rewards)
    for name, values in want.rewards.items():
        np.testing.assert_allclose(got.rewards[name], values[:n], atol=1e-6, rtol=0, err_msg=name)


@pytest.fixture(scope="module")
def episode() -> EpisodeRecord:
    return synthetic_episode(T=60)


def test_mcap_round_trip_is_lossless(episode, tmp_path):
    path = write_episode(tmp_path / "ep.mcap", episode)
    result = read_episode(path)
    assert result.complete and result.steps == episode.num_steps
    got = result.record
    assert_same_steps(got, episode, episode.num_steps)
    for name in ("walls", "global_path", "goal", "people_radius"):
        np.testing.assert_allclose(getattr(got, name), getattr(episode, name), atol=1e-6, err_msg=name)
    for name in ("robot_radius", "lidar_angle_min", "lidar_angle_increment", "lidar_max_range"):
        assert getattr(got, name) == pytest.approx(getattr(episode, name), abs=1e-6), name
    assert got.metrics == episode.metrics
    assert got.meta == episode.meta
    assert [text for _, text in got.events] == [text for _, text in episode.events]
    np.testing.assert_allclose([t for t, _ in got.events], [t for t, _ in episode.events], atol=1e-6)


def test_json_numbers_keep_every_float32():
    """9 significant digits identify every finite float32, across the whole exponent range."""
    bits = np.random.default_rng(0).integers(0, 2**32, 200_000, dtype=np.uint64).astype(np.uint32)
    values = bits.view(np.float32)
    values = values[np.isfinite(values)]
    back = np.array(json.loads(json.dumps(_exact(values))), dtype=np.float32)
    np.testing.assert_array_equal(back, values)
    assert _exact(np.array([np.inf, np.nan, 1.5])) == [None, None, 1.5]


def _conforms(value, schema) -> bool:
    """Minimal JSON Schema check: declared fields only, right JSON types, enum values from oneOf."""
    if "oneOf" in schema:
        return value in {option["const"] for option in schema["oneOf"]}
    kinds = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
    checks = {
        "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
        "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "string": lambda v: isinstance(v, str),
        "boolean": lambda v: isinstance(v, bool),
        "null": lambda v: v is None,
        "array": lambda v: isinstance(v, list) and all(_conforms(item, schema["items"]) for item in v),
        "object": lambda v: (
            isinstance(v, dict)
            and all(
                _conforms(
                    item, schema.get("properties", {}).get(key) or schema.get("additionalProperties") or {}
                )
                for key, item in v.items()
            )
        ),
    }
    return any(checks[kind](value) for kind in kinds)


def test_mcap_topics_match_their_schemas_and_carry_the_config(episode, tmp_path):
    path = write_episode(tmp_path / "ep.mcap", episode)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        topics = {
            ch.topic: (summary.schemas[ch.schema_id], counts[ch.id]) for ch in summary.channels.values()
        }
        assert set(topics) == set(TOPICS)
        for topic, (schema, count) in topics.items():
            assert schema.name == TOPICS[topic] and schema.encoding == "jsonschema"
            assert json.loads(schema.data) == SCHEMAS[schema.name]
            expected = {"/scene/static": 1, "/episode/metrics": 1, "/events": len(episode.events)}
            assert count == expected.get(topic, episode.num_steps), topic
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert channel.message_encoding == "json"
            assert _conforms(json.loads(message.data), SCHEMAS[schema.name]), channel.topic
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = [a.name for a in reader.iter_attachments()]
    assert metadata["config"]["config.planner.v_max"] == "0.6"
    assert metadata["config"]["method"] == "sfw_sac"
    assert float(metadata["metrics"]["path_length"]) == episode.metrics["path_length"]
    assert attachments == ["episode.json"]


def test_cut_file_reads_up_to_its_last_complete_chunk(tmp_path):
    episode = synthetic_episode(T=120)
    path = write_episode(tmp_path / "full.mcap", episode, chunk_size=32 * 1024)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    result = read_episode(cut)
    assert not result.complete
    assert 0 < result.steps < episode.num_steps
    assert_same_steps(result.record, episode, result.steps)
    assert result.record.metrics == {}


KILLED_WRITER = """
import sys, time
from sfw_rl.record import McapEpisodeWriter
from sfw_rl.testing.episodes import synthetic_episode
record = synthetic_episode(T=int(sys.argv[2]))
writer = McapEpisodeWriter(sys.argv[1], record.meta, record.scene(), chunk_size=1024 * 1024)
for i in range(record.num_steps):
    writer.write_step(record.step_record(i))
writer.write_event(record.t[-1], "still running")  # sits in the chunk in progress
print(record.num_steps, flush=True)
time.sleep(300)  # the writer is still open when the test kills this process
"""


def test_writer_killed_with_sigkill_leaves_a_readable_file(tmp_path):
    path, steps = tmp_path / "killed.mcap", 150
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(path), str(steps)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line.strip() == str(steps), proc.stderr.read() if not line else line
        os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(timeout=10) == -signal.SIGKILL
    finally:
        proc.kill()
        proc.wait()
    result = read_episode(path)
    assert not result.complete
    assert 0 < result.steps < steps  # 1 MiB chunks hold ~28 steps: the last one died with the process
    assert "still running" not in [text for _, text in result.record.events]
    assert_same_steps(result.record, synthetic_episode(T=steps), result.steps)


def test_step_shapes_are_checked_with_the_field_name(episode, tmp_path):
    with pytest.raises(
        ValueError, match=r"EpisodeRecord\.robot_pose: expected shape \(T=60, 3\), got \(60, 2\)"
    ):
        EpisodeRecord(**{**vars(episode), "robot_pose": episode.robot_pose[:, :2]})
    with pytest.raises(ValueError, match=r"EpisodeRecord\.people_vel"):
        EpisodeRecord(**{**vars(episode), "people_vel": episode.people_vel[:, :2]})
    with pytest.raises(ValueError, match="candidates and candidate_costs must be given together"):
        EpisodeRecord(**{**vars(episode), "candidate_costs": None})
    step = episode.step_record(0)
    with McapEpisodeWriter(tmp_path / "ep.mcap", episode.meta, episode.scene()) as writer:
        writer.write_step(step)
        fewer_beams = StepRecord(**{**vars(step), "lidar_ranges": step.lidar_ranges[:10]})
        with pytest.raises(ValueError, match="lidar_ranges"):
            writer.write_step(fewer_beams)
    assert read_episode(tmp_path / "ep.mcap").steps == 1


def test_missing_zstandard_falls_back_to_lz4(episode, tmp_path, monkeypatch):
    from mcap import writer as mcap_writer

    monkeypatch.setattr(mcap_writer, "zstandard", None)
    with pytest.warns(UserWarning, match="using 'lz4'"):
        path = write_episode(tmp_path / "ep.mcap", episode)
    assert read_episode(path).steps == episode.num_steps


def _rrd_steps(path: Path) -> dict[str, set[int]]:
    """entity path -> the step times it has data at, read back with rerun's chunk API."""
    from rerun.chunk import RrdReader

    found: dict[str, set[int]] = {}
    for chunk in RrdReader(path).store().stream():
        batch = chunk.to_record_batch()
        steps = found.setdefault(chunk.entity_path, set())
        if "step" in batch.schema.names:
            steps.update(batch.column("step").to_pylist())
    return found


def test_rrd_verifies_and_has_the_expected_entities(episode, tmp_path):
    path = write_rrd(episode, tmp_path / "ep.rrd")
    cli = Path(sys.executable).with_name("rerun")
    if not cli.exists():
        pytest.skip(f"rerun CLI not found next to {sys.executable}")
    verify = subprocess.run([cli, "rrd", "verify", path], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stdout + verify.stderr

    steps = _rrd_steps(path)
    static = {"/world/walls", "/world/global_path", "/world/goal"}
    per_step = {
        "/world/robot",
        "/world/robot/heading",
        "/world/people",
        "/world/lidar",
        "/world/candidates",
        "/world/waypoint",
        *(f"/weights/{n}" for n in ("w_d", "w_h", "w_v", "w_o", "w_s")),
        *(f"/costs/{n}" for n in ("C_d", "C_h", "C_v", "C_o", "C_s", "J")),
        *(f"/reward/{n}" for n in episode.rewards),
    }
    assert static | per_step | {"/events"} <= set(steps)
    for entity in per_step:
        assert len(steps[entity]) == episode.num_steps, entity
    assert len(steps["/events"]) == len(episode.events)


def test_view_converts_and_rejects_bad_files(episode, tmp_path, capsys):
    mcap = write_episode(tmp_path / "run.mcap", episode)
    assert view.main([str(mcap)]) == 0
    rrd = tmp_path / "run.rrd"
    assert capsys.readouterr().out.strip() == str(rrd)
    assert len(_rrd_steps(rrd)["/world/robot"]) == episode.num_steps

    cut = tmp_path / "cut.mcap"
    cut.write_bytes(mcap.read_bytes()[: mcap.stat().st_size * 2 // 3])
    converted = mcap_to_rrd(cut, tmp_path / "cut.rrd")
    assert 0 < len(_rrd_steps(converted)["/world/robot"]) < episode.num_steps

    before = mcap.read_bytes()  # --out naming the recording itself: refused, the recording kept
    assert view.main([str(mcap), "--out", str(tmp_path / "." / "run.mcap")]) == 2
    assert capsys.readouterr().err == (f"error: {tmp_path / '.' / 'run.mcap'}: --out names the recording itself; "
                                       "give the .rrd another name\n")
    assert mcap.read_bytes() == before

    missing = tmp_path / "missing.mcap"
    assert view.main([str(missing)]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and err.count("\n") == 1

    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(b"not an mcap file at all")
    proc = subprocess.run(
        [sys.executable, "-m", "sfw_rl.view", str(corrupt)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and str(corrupt) in proc.stderr and proc.stderr.count("\n") == 1
    with pytest.raises(RecordingError, match="not an MCAP file"):
        read_episode(corrupt)

    damaged = bytearray(mcap.read_bytes())
    damaged[len(damaged) // 2 : len(damaged) // 2 + 64] = bytes(64)  # inside a compressed chunk
    corrupt.write_bytes(damaged)
    assert view.main([str(corrupt)]) == 2
    assert "corrupt MCAP data" in capsys.readouterr().err
