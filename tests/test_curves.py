"""``baselines.curves``: learning curves read from run folders, their intervals, the baseline
line only where t = 0 is the baseline, and the CLI's one-line refusals."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from baselines import curves, stats

FOOTHOLD = "frog_env/FrogCrossFoothold-v0"


def _run(folder: Path, rows: list[tuple[int, float]], *, episodes: int = 4, **config) -> Path:
    folder.mkdir(parents=True)
    lines = ["timesteps,mean_return,std_return,success_rate,mean_ep_length"]
    lines += [f"{t},1,0,{rate:.6g},10" for t, rate in rows]
    (folder / "learning_curve.csv").write_text("\n".join(lines) + "\n")
    cfg = {
        "env_id": config.get("env_id", FOOTHOLD),
        "args": {"eval_episodes": episodes, "zero_init_actor": config.get("zero", True)},
    }
    (folder / "config.json").write_text(json.dumps(cfg))
    return folder


def test_read_run_recovers_counts_and_the_baseline(tmp_path: Path) -> None:
    curve = curves.read_run(_run(tmp_path / "r", [(0, 22 / 24), (4096, 20 / 24)], episodes=24))
    assert curve.successes == (22, 20) and curve.timesteps == (0, 4096)
    assert curve.baseline == pytest.approx(22 / 24)
    rows = curve.intervals()
    assert tuple(rows[1]) == pytest.approx(stats.success_interval(20, 24))


@pytest.mark.parametrize(
    ("env_id", "zero"),
    [("frog_env/FrogCross-v0", True), (FOOTHOLD, False)],
    ids=["no controller", "actor at SB3's init"],
)
def test_no_baseline_line_unless_t0_is_the_baseline(
    tmp_path: Path, env_id: str, zero: bool
) -> None:
    curve = curves.read_run(_run(tmp_path / "r", [(0, 0.5)], env_id=env_id, zero=zero))
    assert curve.baseline is None


def test_a_rate_that_is_no_count_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"success_rate=0\.3 is not a count out of 4"):
        curves.read_run(_run(tmp_path / "r", [(0, 0.3)]))


def test_entry_runs_groups_by_entry_with_seeds_in_order(tmp_path: Path) -> None:
    for seed in (10, 2):
        _run(tmp_path / f"ppo_foothold__seed{seed}", [(0, 0.5)])
    _run(tmp_path / "ppo_amplitude__seed0", [(0, 0.25), (64, 0.5)])
    (tmp_path / "notes").mkdir()
    groups = curves.entry_runs(tmp_path)
    assert list(groups) == ["ppo_amplitude", "ppo_foothold"]
    assert [c.label for c in groups["ppo_foothold"]] == ["seed 2", "seed 10"]


def test_cli_draws_the_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    _run(tmp_path / "m" / "ppo_foothold__seed0", [(0, 0.75), (64, 0.5)])
    out = tmp_path / "lc.png"
    assert curves.main([str(tmp_path / "m"), "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert "ppo_foothold seed 0: 3/4 2/4 at t = 0, 64" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["{t}/missing", "--out", "{t}/a.png"], r"argument models: '.*missing': no such directory"),
        (["{t}", "--out", "{t}/a.txt"], r"argument --out: '.*a\.txt' must end in one of \.png"),
        (["{t}", "--out", "/proc/a.png"], r"argument --out: '/proc/a\.png': cannot create"),
    ],
    ids=["models missing", "unknown format", "out unwritable"],
)
def test_bad_argument_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], pattern: str
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        curves.main([a.format(t=tmp_path) for a in argv])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len([line for line in err if line.startswith("python -m baselines.curves: error:")]) == 1
    assert any(re.search(pattern, line) for line in err)


def test_a_folder_without_runs_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert curves.main([str(tmp_path), "--out", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: models={str(tmp_path)!r} has no ENTRY__seedK/learning_curve.csv"]
    assert not (tmp_path / "a.png").exists()
