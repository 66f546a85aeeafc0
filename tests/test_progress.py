"""Progress output for people and for log files: bars on a terminal, plain lines (never bar redraws
joined by carriage returns) when the output is redirected."""

from types import SimpleNamespace

from sfw_rl.envs.rollout import EpisodeProgress
from sfw_rl.train import Progress


def test_a_redirected_evaluation_prints_plain_lines_with_counts_and_eta(capsys):
    bar = EpisodeProgress("paper_train: 4 episodes", 4, every_s=0.0)  # pytest's stderr is not a terminal
    bar.update(1)
    bar.update(3)
    bar.close()
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.strip().splitlines()
    assert lines[0].startswith("paper_train: 4 episodes: 1/4 episodes, elapsed ") and "ETA" in lines[0]
    assert lines[-1].startswith("paper_train: 4 episodes: 4/4 episodes") and lines[-1].endswith("ETA 0 s")


def test_before_any_episode_ends_the_eta_is_bounded_by_the_steps(capsys):
    bar = EpisodeProgress("office: 8 episodes", 8, every_s=0.0, steps=100)
    bar.update(0)  # no step count yet: unknown, not nan
    bar.update(0, 25)  # a quarter of the longest episode's steps: at most 3x the elapsed time left
    bar.update(8, 40)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0].endswith("ETA ?")
    assert "0/8 episodes" in lines[1] and "ETA <= " in lines[1] and lines[1].endswith("(step 25/100)")
    assert lines[2].endswith("ETA 0 s")


def test_no_label_is_silent(capsys):
    bar = EpisodeProgress(None, 3, every_s=0.0)
    bar.update(3)
    bar.close()
    assert capsys.readouterr().err == ""


def test_training_progress_decides_by_the_terminal_unless_told(capsys):
    cfg = lambda progress: SimpleNamespace(  # noqa: E731
        collector=SimpleNamespace(total_frames=100), logger=SimpleNamespace(progress=progress, print_every_frames=50))
    auto = Progress(cfg(None), 0)  # stdout is captured, not a terminal: status lines, no bar
    auto.update(50, 50, {"train/fps": 10.0}, {})
    auto.close()
    out = capsys.readouterr().out
    assert out.startswith("train: frames 50/100 | 10 frames/s") and "\r" not in out
    forced = Progress(cfg(True), 0)  # logger.progress=true: a bar even here, and no status lines
    forced.update(50, 50, {}, {})
    forced.close()
    assert "train: frames" not in capsys.readouterr().out
