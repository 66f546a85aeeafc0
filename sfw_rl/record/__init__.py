"""Episode recording: :class:`EpisodeRecord` in, MCAP files (Foxglove) and Rerun recordings out.

The Rerun side lives in :mod:`sfw_rl.record.rerun_writer` and is not imported here, so that a training
or evaluation process that only writes MCAP never pays for importing rerun.
"""

from sfw_rl.record.episode import (
    COST_NAMES,
    WEIGHT_NAMES,
    EpisodeRecord,
    EpisodeScene,
    StepRecord,
    synthetic_episode,
)
from sfw_rl.record.mcap_reader import ReadResult, RecordingError, read_episode
from sfw_rl.record.mcap_writer import McapEpisodeWriter, write_episode

__all__ = [
    "COST_NAMES",
    "WEIGHT_NAMES",
    "EpisodeRecord",
    "EpisodeScene",
    "McapEpisodeWriter",
    "ReadResult",
    "RecordingError",
    "StepRecord",
    "read_episode",
    "synthetic_episode",
    "write_episode",
]
