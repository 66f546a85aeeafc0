"""Generated scenario sets kept on disk, so a process never generates a set it (or an earlier run) already
made.

Why: one generated scenario costs ~35-90 ms of one core (A* paths, clearance checks, the people's routes),
so ``scenario=train``'s 1,000 scenarios took about a minute at every start of ``sac_default`` or
``sac_ratio1``, and the 64 of the validation set several seconds in every process that evaluates (the
trainer, its background evaluator, ``evaluate``). A set is a pure function of the world, the generator's
config, the robot radius, the seed and the count, and of the code that generates it; the file's name hashes
all of them (the code as the source of ``sfw_rl/sim`` and ``sfw_rl/worlds`` plus numpy's and torch's
versions), so a change to any of them generates afresh instead of reading a stale set.

Files are JSON (floats written with ``repr``, so they read back bit for bit; nothing in them is executed)
under ``$SFW_RL_CACHE_DIR``, else ``$XDG_CACHE_HOME/sfw_rl`` or ``~/.cache/sfw_rl``, in ``scenarios/``;
written to a temporary name and renamed, so processes starting together never read half a file; and while one
process generates a set it holds a lock beside it (``*.json.lock``, ``flock``), so the others started with it (a
sweep's jobs on a cold cache) wait and read its file instead of generating the same set again at once.
``SFW_RL_SCENARIO_CACHE=0`` turns the cache off. A file that cannot be read is generated again and replaced
(with a warning); a cache directory that cannot be written leaves the set uncached.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import tempfile
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from sfw_rl.mkl_on_amd import cache_root
from sfw_rl.sim.world import PedestrianSpec, Randomisation, Scenario, World

FORMAT = 2  # bumped when the file layout changes (2: the set's notes)
_PACKAGE = Path(__file__).resolve().parents[1]
_CODE_DIRS = ("sim", "worlds")  # everything generation runs (geometry, distance field, A*, the generator)


def cache_dir() -> Path:
    """Where generated sets are kept (see the module docstring)."""
    return Path(os.environ.get("SFW_RL_CACHE_DIR") or cache_root()) / "scenarios"


def enabled() -> bool:
    return os.environ.get("SFW_RL_SCENARIO_CACHE", "1") != "0"


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the generating code's source and of the numeric libraries it runs on."""
    import torch

    h = hashlib.sha256(f"{FORMAT} numpy {np.__version__} torch {torch.__version__}".encode())
    for d in _CODE_DIRS:
        for path in sorted((_PACKAGE / d).rglob("*.py")):
            h.update(str(path.relative_to(_PACKAGE)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def _array_key(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return f"{a.dtype}{a.shape}{hashlib.sha256(a.tobytes()).hexdigest()}"


def set_key(world: World, generator_cfg: Any, robot_radius: float, n: int, seed: int) -> str:
    """The file name's hash: the world's geometry and scenarios (held-out ones steer the generator), the
    generator's config, the robot radius, the count, the seed and :func:`code_fingerprint`."""
    parts = [code_fingerprint(), world.name, repr(tuple(map(float, world.bounds))),
             *(_array_key(a) for a in (world.segments, world.circles, world.boxes, world.segment_group)),
             repr(sorted(world.scenarios.items())), repr(dataclasses.asdict(generator_cfg)),
             repr(float(robot_radius)), str(int(n)), str(int(seed))]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:24]


def scenario_to_json(s: Scenario) -> dict:
    return dataclasses.asdict(s)


def scenario_from_json(d: dict) -> Scenario:
    """The inverse of :func:`scenario_to_json` (tuples where the dataclasses hold tuples)."""
    peds = tuple(PedestrianSpec(**{**p, "start": tuple(p["start"]),
                                   "waypoints": tuple(tuple(w) for w in p["waypoints"])})
                 for p in d["pedestrians"])
    rz = d["randomisation"]
    return Scenario(name=d["name"], description=d["description"], start=tuple(d["start"]), goal=tuple(d["goal"]),
                    pedestrians=peds, randomisation=Randomisation(**{**rz, "speed_scale": tuple(rz["speed_scale"])}),
                    time_limit=d["time_limit"])


def cached_scenarios(world: World, generator_cfg: Any, robot_radius: float, n: int, seed: int,
                     generate: Callable[[], list[Scenario]], notes: list[str] | None = None,
                     describe: Callable[[], list[str]] | None = None) -> list[Scenario]:
    """The set ``generate()`` makes, read from the cache when an identical set was made before (see the
    module docstring), else generated and stored. ``describe()``, called after ``generate()``, says what is
    off with the set; its lines are stored with it and, read back or new, appended to ``notes``."""
    scenarios, found = _cached(world, generator_cfg, robot_radius, n, seed, generate, describe or list)
    if notes is not None:
        notes.extend(found)
    return scenarios


def _cached(world: World, generator_cfg: Any, robot_radius: float, n: int, seed: int,
            generate: Callable[[], list[Scenario]], describe: Callable[[], list[str]]
            ) -> tuple[list[Scenario], list[str]]:
    """:func:`cached_scenarios`' set and its notes."""
    if not enabled():
        scenarios = generate()
        return scenarios, describe()
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", world.name)  # a world's name, made safe for a file name
    path = cache_dir() / f"{name}-{n}-{seed}-{set_key(world, generator_cfg, robot_radius, n, seed)}.json"
    seen = _stamp(path)
    kept = _read(path, n)
    if kept is not None:
        return kept
    with _generating(path):
        if _stamp(path) != seen:  # written meanwhile by the process that held the lock before this one
            kept = _read(path, n)
            if kept is not None:
                return kept
        scenarios = generate()
        found = describe()
        _write(path, world, n, seed, scenarios, found)
    return scenarios, found


def _stamp(path: Path) -> tuple[int, int, int] | None:
    """``path``'s inode, modification time and size, None when it does not exist (a file another process
    renamed into its place has a new stamp)."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_ino, st.st_mtime_ns, st.st_size


def _read(path: Path, n: int) -> tuple[list[Scenario], list[str]] | None:
    """The set in ``path`` and its notes, or None when there is none (a file that cannot be read: with a
    warning)."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
        scenarios = [scenario_from_json(d) for d in data["scenarios"]]
        if not isinstance(data["notes"], list):
            raise TypeError(f"notes: expected a list, got {type(data['notes']).__name__}")
        notes = [str(line) for line in data["notes"]]
        if len(scenarios) == n:
            return scenarios, notes
        raise ValueError(f"{len(scenarios)} scenarios, expected {n}")
    except (OSError, ValueError, KeyError, TypeError) as e:
        warnings.warn(f"{path}: unreadable cached scenario set ({e}); generating it again", RuntimeWarning,
                      stacklevel=3)
        return None


@contextmanager
def _generating(path: Path) -> Iterator[None]:
    """Hold an exclusive lock beside ``path`` while its set is generated, so a second process waits for the
    file instead of generating it too. Where there is no ``flock`` (Windows, some network file systems) or the
    folder cannot be written, nothing is locked: at worst two processes generate the same set."""
    try:
        import fcntl

        path.parent.mkdir(parents=True, exist_ok=True)
        lock = open(path.with_name(path.name + ".lock"), "a")  # noqa: SIM115 (closed below)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file is closed, or when its process dies
        except OSError:  # a file system without locks (some network mounts): go on unlocked
            pass
        yield
    finally:
        lock.close()


def _write(path: Path, world: World, n: int, seed: int, scenarios: list[Scenario], notes: list[str]) -> None:
    """Store the set and its notes at ``path`` (written to a temporary name, then renamed into place)."""
    text = json.dumps({"format": FORMAT, "world": world.name, "n": n, "seed": seed, "notes": notes,
                       "scenarios": [scenario_to_json(s) for s in scenarios]})
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as f:
            tmp = f.name
            f.write(text)
        os.replace(tmp, path)
    except OSError:  # a read-only or full cache directory: the set is simply not kept
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
