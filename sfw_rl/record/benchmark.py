"""Cost of recording, per simulation step, on synthetic episodes: ``python -m sfw_rl.record.benchmark``.

Reports what recording adds to an evaluation run: streaming MCAP writes (``write_step``, including the
final index), reading the file back, and the MCAP -> Rerun conversion. Each figure is the best of
``repeats`` runs, in milliseconds per step, so that it reflects the code and not a busy machine.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sfw_rl.record.episode import EpisodeRecord, synthetic_episode
from sfw_rl.record.mcap_reader import read_episode
from sfw_rl.record.mcap_writer import McapEpisodeWriter
from sfw_rl.record.rerun_writer import write_rrd


def _best(fn: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def _timed_stream(record: EpisodeRecord, path: Path) -> float:
    """Seconds spent in the streaming writer alone (step records are built before the clock starts)."""
    steps = [record.step_record(i) for i in range(record.num_steps)]
    start = time.perf_counter()
    with McapEpisodeWriter(path, record.meta, record.scene()) as writer:
        for step in steps:
            writer.write_step(step)
        writer.close(record.metrics)
    return time.perf_counter() - start


def run(steps: int = 500, repeats: int = 3) -> dict[str, float]:
    """ms/step of each recording stage for a ``steps``-long episode (3 people, 360 beams, 44 candidates)."""
    record = synthetic_episode(T=steps)
    with tempfile.TemporaryDirectory() as tmp:
        mcap, rrd = Path(tmp) / "episode.mcap", Path(tmp) / "episode.rrd"
        stream_s = min(_timed_stream(record, mcap) for _ in range(repeats))
        read_s = _best(lambda: read_episode(mcap), repeats)
        rrd_s = _best(lambda: write_rrd(record, rrd), repeats)
        return {
            "steps": float(steps),
            "mcap_write_ms_per_step": 1e3 * stream_s / steps,
            "mcap_read_ms_per_step": 1e3 * read_s / steps,
            "rrd_convert_ms_per_step": 1e3 * rrd_s / steps,
            "mcap_to_rrd_ms_per_step": 1e3 * (read_s + rrd_s) / steps,
            "mcap_kib_per_step": mcap.stat().st_size / 1024 / steps,
            "rrd_kib_per_step": rrd.stat().st_size / 1024 / steps,
        }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
