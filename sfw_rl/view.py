"""Turn an episode recording (.mcap) into a Rerun recording (.rrd) and optionally open the viewer.

    python -m sfw_rl.view run.mcap               # writes run.rrd next to it
    python -m sfw_rl.view run.mcap --out x.rrd --spawn

Exit codes: 0 converted, 2 the input is missing, unreadable or not an sfw_rl recording, or the output
cannot be written or is the input itself (one line on stderr naming the file). A file cut short by a
killed run converts up to its last complete chunk, with a note on stderr.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from sfw_rl.record.mcap_reader import RecordingError, read_episode
from sfw_rl.record.rerun_writer import write_rrd


def _parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m sfw_rl.view", description=__doc__.splitlines()[0])
    parser.add_argument("mcap", type=Path, help="episode recording written by sfw_rl.record")
    parser.add_argument("--out", type=Path, default=None, help="output .rrd (default: same name, .rrd)")
    parser.add_argument("--spawn", action="store_true", help="open the converted file in the Rerun viewer")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    out = args.out or args.mcap.with_suffix(".rrd")
    if out.resolve() == args.mcap.resolve():  # writing would replace the recording it reads
        print(f"error: {out}: --out names the recording itself; give the .rrd another name", file=sys.stderr)
        return 2
    try:
        result = read_episode(args.mcap)
    except RecordingError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        out.parent.mkdir(parents=True, exist_ok=True)  # as the other apps' --out
        write_rrd(result.record, out)
    except OSError as e:
        print(f"error: {out}: cannot write ({e.strerror or e})", file=sys.stderr)
        return 2
    if not result.complete:
        print(f"note: {args.mcap} was cut short; converted its first {result.steps} steps", file=sys.stderr)
    print(out)
    if args.spawn:
        # the viewer outlives this command; `python -m rerun` is the binary shipped with rerun-sdk
        subprocess.Popen([sys.executable, "-m", "rerun", str(out)], start_new_session=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
