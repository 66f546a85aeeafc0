"""Episode recording: :class:`EpisodeRecord` in, MCAP files (Foxglove) and Rerun recordings out.

The Rerun side lives in :mod:`sfw_rl.record.rerun_writer` and is not imported here, so that a training
or evaluation process that only writes MCAP never pays for importing rerun. :func:`write_batch` turns an
evaluation's ``EpisodeBatch`` into files (see :mod:`sfw_rl.record.from_batch`).
"""

from sfw_rl.record.episode import (
    COST_NAMES,
    WEIGHT_NAMES,
    EpisodeRecord,
    EpisodeScene,
    StepRecord,
)
from sfw_rl.record.from_batch import episode_records, write_batch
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
    "episode_records",
    "read_episode",
    "write_batch",
    "write_episode",
]
