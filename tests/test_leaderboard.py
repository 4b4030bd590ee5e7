"""Tests of baselines/leaderboard.py and baselines/board/: numbers, statistics, entries, the
board's files, training-run reuse, and a tiny run end to end."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines import leaderboard as lb  # noqa: E402
from baselines import stats  # noqa: E402
from baselines.board import entries, figures, files, publish, runs  # noqa: E402
from baselines.formatting import as_float, fmt_number  # noqa: E402

ENTRIES = [
    "scripted",
    "blind",
    "random",
    "foothold_feedback",
    "amplitude_feedback",
    "ppo_foothold",
    "ppo_amplitude",
    "ppo_scratch",
]
SMALL_SUITES = ["flat", "sparse", "robust"]
FIGURE_KEYS = {"mean", "ci95", "per_seed", "spread", "n_seeds", "n_episodes", "aggregate"}


# --------------------------------------------------------------------------- numbers


def test_as_float_and_fmt_number() -> None:
    assert math.isnan(as_float(None)) and as_float(np.float32(1.5)) == 1.5
    assert as_float(np.int64(3)) == 3.0 and isinstance(as_float(3), float)
    for bad in (True, np.bool_(False), "1", [1.0]):
        with pytest.raises(TypeError, match="must be a real number or None"):
            as_float(bad)
    assert fmt_number(0.1234, 100, ".0f") == "12" and fmt_number(2.0) == "2.00"
    assert fmt_number(None) == fmt_number(math.nan) == fmt_number(math.inf) == "-"


# --------------------------------------------------------------------------- statistics


def test_rates_get_exact_binomial_intervals() -> None:
    one = figures.rate_figure([[0.0, 1.0, 1.0, 0.0, 1.0]])
    assert (one["mean"], *one["ci95"]) == pytest.approx(stats.success_interval(3, 5))
    assert one["aggregate"] == "mean" and one["interval"] == "clopper-pearson"
    assert one["n_episodes"] == 5 and one["n_seeds"] == 1 and one["per_seed"] == [0.6]
    all_ok = figures.rate_figure([[1.0] * 20])
    assert all_ok["mean"] == 1.0 and all_ok["ci95"][1] == 1.0 and all_ok["ci95"][0] < 0.9
    seeds = [[1.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 0.0]]
    many = figures.rate_figure(seeds)
    assert (many["mean"], *many["ci95"]) == pytest.approx(
        stats.pooled_success_interval([2, 1, 3], [4, 4, 4])
    )
    assert many["per_seed"] == pytest.approx([0.5, 0.25, 0.75])
    assert many["spread"] == pytest.approx([0.25, 0.75]) and many["n_seeds"] == 3


def test_other_figures_mean_or_iqm_across_seeds() -> None:
    one = figures.value_figure([[0.0, 1.0, 1.0, 0.0]])
    assert one["aggregate"] == "mean" and one["mean"] == pytest.approx(0.5)
    assert 0.0 <= one["ci95"][0] < 0.5 < one["ci95"][1] <= 1.0
    assert one["n_episodes"] == 4 and one["n_seeds"] == 1
    seeds = [[0.0, 0.2], [0.5, 0.5, 0.7], [1.0, 0.8, math.nan]]
    many = figures.value_figure(seeds)
    means = [0.1, 0.5666666666666667, 0.9]
    np.testing.assert_allclose(many["per_seed"], means)
    assert many["aggregate"] == "iqm"
    assert many["mean"] == pytest.approx((means[0] + 4 * means[1] + means[2]) / 6)
    assert many["spread"] == pytest.approx([0.1, 0.9]) and many["n_episodes"] == 7
    lo, hi = many["ci95"]
    assert lo <= many["mean"] <= hi and lo >= 0.0 and hi <= 1.0
    assert figures.value_figure(seeds) == many  # seeded bootstrap: reproducible
    empty = figures.value_figure([[math.nan], [math.nan]])
    assert math.isnan(empty["mean"]) and empty["n_seeds"] == 0


def test_seeds_of_the_same_episodes_share_their_episode_resample() -> None:
    """Three seeds that ran the same episodes are not three times the evidence: identical
    seeds get exactly the one seed's interval (resampled separately, it was sqrt(3)
    narrower), and a seed's NaN episodes stay out of its own mean only."""
    rng = np.random.default_rng(1)
    values = rng.normal(3.0, 1.0, size=100).tolist()
    one = figures.value_figure([values])
    same = figures.value_figure([values, values, values])
    assert same["interval"] == "two-level bootstrap, same episodes"
    assert same["mean"] == pytest.approx(one["mean"])
    assert same["ci95"] == pytest.approx(one["ci95"])
    other = rng.normal(3.0, 1.0, size=100)
    mixed = figures.value_figure([values, other.tolist(), values])
    independent = figures._independent_replicates(
        [np.asarray(values), other, np.asarray(values)], 2000, 0
    )
    width = mixed["ci95"][1] - mixed["ci95"][0]
    assert width > np.subtract(*np.quantile(independent, [0.975, 0.025]))
    holes = [*values[:-1], math.nan]
    with_nan = figures.value_figure([holes, holes])
    assert with_nan["mean"] == pytest.approx(np.mean(values[:-1]))
    assert all(math.isfinite(x) for x in with_nan["ci95"])


def test_a_flag_is_not_read_as_a_number_outside_the_rates() -> None:
    res = {"episodes": [{"suite": "a", "index": 0, "success": 1, "speed": True}]}
    with pytest.raises(ValueError, match="success=1 must be true or false"):
        figures.episode_values(res, "a", "success")
    with pytest.raises(TypeError, match="True must be a real number"):
        figures.episode_values(res, "a", "speed")


def test_entry_parsing_and_bad_entries(capsys: pytest.CaptureFixture[str]) -> None:
    assert lb.parse_entry("mine=runs/a/model.zip") == ("mine", "runs/a/model.zip")
    assert lb.parse_entry("x=pkg.mod:Cls") == ("x", "pkg.mod:Cls")
    for bad in ("mine", "=a.zip", "mine="):
        with pytest.raises(ValueError, match="NAME=SPEC"):
            lb.parse_entry(bad)
    with pytest.raises(SystemExit):
        lb.main(["--entry", "mine=nowhere/model.zip"])
    assert "nowhere/model.zip: model file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        lb.main(["--entry", "scripted=blind"])
    assert "builtin entry" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        lb.main(["--only", "nope"])
    capsys.readouterr()
    with pytest.raises(SystemExit):
        lb.main(["--robots", "0"])
    assert "argument --robots: '0' must be in [1, 64]" in capsys.readouterr().err
    assert lb.CONFIGS["full"].robots == 8 and lb.CONFIGS["small"].robots == 1
    with pytest.raises(ValueError, match="robots=0 must be an int >= 1"):
        dataclasses.replace(lb.CONFIGS["full"], robots=0)


def _results_file(path: Path, success: dict[tuple[str, int], bool]) -> str:
    from baselines.results_io import write_results

    episodes = [{"suite": s, "index": i, "success": ok} for (s, i), ok in success.items()]
    write_results({"config": {}, "summary": {}, "episodes": episodes}, path)
    return str(path)


def test_paired_differences_match_episode_by_episode(tmp_path: Path) -> None:
    base = {("a", 0): True, ("a", 1): False, ("a", 2): True, ("a", 3): False}
    better = {("a", 3): True, ("a", 2): True, ("a", 1): True, ("a", 0): True}  # any order
    same = dict(base)
    board = {
        "config": {"suites": ["a"]},
        "entries": {
            "scripted": {"policies": [{"results": _results_file(tmp_path / "b.json", base)}]},
            "mine": {
                "policies": [
                    {"results": _results_file(tmp_path / "m0.json", better)},
                    {"results": _results_file(tmp_path / "m1.json", same)},
                    {"results": _results_file(tmp_path / "m2.json", better)},
                ]
            },
        },
    }
    results = figures.load_runs(board)
    assert isinstance(results, dict)
    fig = figures.paired_with_baseline(results, ["a"])["mine"]["a"]
    assert fig["per_seed"] == pytest.approx([0.5, 0.0, 0.5])  # +2 of 4, 0, +2 of 4
    assert fig["pairs"] == 12 and fig["flips"] == 4
    b = np.array([1, 0, 1, 0])
    pooled = stats.pooled_paired_interval([(np.ones(4), b), (b, b), (np.ones(4), b)])
    assert (fig["mean"], *fig["ci95"]) == pytest.approx(pooled)
    assert fig["mean"] == pytest.approx(1 / 3) and fig["interval"] == "pooled tango"
    one = figures.paired_with_baseline(
        {"scripted": results["scripted"], "x": results["mine"][:1]}, ["a"]
    )
    assert (one["x"]["a"]["mean"], *one["x"]["a"]["ci95"]) == pytest.approx(
        stats.paired_difference_interval(np.ones(4), b)
    )
    del results["scripted"]
    assert figures.paired_with_baseline(results, ["a"]) == {}
    board["entries"]["mine"]["policies"][1]["results"] = str(tmp_path / "gone.json")
    assert figures.load_runs(board) == [f"{tmp_path / 'gone.json'} not found"]


# --------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def tiny_board(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    base = tmp_path_factory.mktemp("leaderboard")
    runs, out = base / "runs", base / "out"
    cmd = [
        sys.executable, "-m", "baselines.leaderboard", "--config", "small", "--timesteps", "64",
        "--runs-dir", str(runs), "--out-dir", str(out), "--no-progress",
    ]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return runs, out, proc.stdout


def test_tiny_leaderboard_outputs(tiny_board: tuple[Path, Path, str]) -> None:
    runs, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    assert set(board) == {"config", "entries", "paired"}
    cfg = board["config"]
    assert cfg["suites"] == SMALL_SUITES and cfg["episodes"] == cfg["robust_episodes"] == 1
    assert cfg["suite_episodes"] == dict.fromkeys(SMALL_SUITES, 1)
    assert cfg["split"] == "test" and cfg["train_seeds"] == [0] and cfg["timesteps"] == 64
    assert cfg["command"].startswith("python -m baselines.leaderboard --config small")
    assert {"created", "machine", "versions", "source", "ci_method", "wall_time_s"} <= set(cfg)
    assert list(board["entries"]) == ENTRIES
    for name, entry in board["entries"].items():
        assert {"kind", "env_id", "policies", "n_seeds", "aggregate", "suites"} <= set(entry)
        assert list(entry["suites"]) == SMALL_SUITES, name
        for suite, figs in entry["suites"].items():
            for fig, *_ in entries.FIGURES:
                assert FIGURE_KEYS <= set(figs[fig]), (name, suite, fig)
                assert figs[fig]["n_seeds"] <= 1
            if suite in entry["not_applicable"]:  # not run: no figure, no outcome
                assert figs["success"]["mean"] is None and figs["success"]["n_episodes"] == 0
                assert sum(figs["outcomes"].values()) == 0
                continue
            assert 0.0 <= figs["success"]["mean"] <= 1.0
            assert sum(figs["outcomes"].values()) == 1
    # FrogCross-v0 has no controller whose believed leg length 'robust' could perturb
    refused = {n: e["not_applicable"] for n, e in board["entries"].items() if e["not_applicable"]}
    assert list(refused) == ["ppo_scratch"] and list(refused["ppo_scratch"]) == ["robust"]
    assert "leg_length_scale" in refused["ppo_scratch"]["robust"]
    assert board["entries"]["ppo_scratch"]["env_id"] == "frog_env/FrogCross-v0"
    assert cfg["checkpoint"] == "best"
    assert board["entries"]["ppo_foothold"]["policies"][0]["spec"].endswith(
        "ppo_foothold__seed0/best/model.zip"
    )
    md = (out / "LEADERBOARD.md").read_text()
    assert "| entry | seeds | suite | success % |" in md
    assert cfg["command"] in md and cfg["created"] in md
    if cfg["source"]["commit"]:  # a git checkout (CI's clean clone is one)
        assert f"commit `{cfg['source']['commit'][:12]}`" in md
    assert all(f"| {name} |" in md for name in ENTRIES)
    png = (out / "leaderboard.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    for name in ("ppo_foothold", "ppo_amplitude", "ppo_scratch"):
        assert (runs / f"{name}__seed0" / "model.zip").is_file()
    assert (runs / "eval" / "scripted__policy.json").is_file()
    assert json.loads((runs / "leaderboard.json").read_text()) == board  # the kept copy
    paired = board["paired"]
    assert paired["baseline"] == "scripted" and list(paired["entries"]) == ENTRIES[1:]
    for name, per_suite in paired["entries"].items():
        for suite in SMALL_SUITES:
            fig = per_suite[suite]
            if suite in refused.get(name, {}):
                assert fig["pairs"] == 0 and fig["mean"] is None
                continue
            assert fig["pairs"] == 1 and fig["flips"] in (0, 1), (name, suite)
            assert fig["mean"] in (-1.0, 0.0, 1.0) and fig["flips"] == abs(fig["mean"])
    assert "### Nominal track: success against `scripted`, paired by episode" in md
    assert "### Robustness track: success against `scripted`, paired by episode" in md
    assert "| ppo_scratch | 1 | robust | n/a | n/a |" in md
    assert "n/a: not run, the entry's env refuses the suite: `ppo_scratch` on `robust`" in md


def test_tiny_board_statistics_and_resolvable_difference(tiny_board) -> None:
    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    assert board["config"]["statistics"] == figures.STATISTICS
    success = board["entries"]["scripted"]["suites"]["flat"]["success"]
    k = round(success["mean"])
    assert [success["mean"], *success["ci95"]] == pytest.approx(stats.success_interval(k, 1))
    assert board["paired"]["resolvable"] == dict.fromkeys(SMALL_SUITES)  # 1 episode: none
    md = (out / "LEADERBOARD.md").read_text()
    assert "Clopper-Pearson" in md and "Tango" in md
    assert "| *smallest resolvable* | - (1 ep) | - (1 ep) | |" in md  # nominal: flat, sparse
    assert "| *smallest resolvable* | - (1 ep) | |" in md  # robustness: robust
    assert "An interval that contains 0 is no evidence of a difference" in md


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_render_rewrites_the_outputs_without_evaluating(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, out, _ = tiny_board
    assert lb.main(["--render", str(out / "leaderboard.json"), "--out-dir", str(tmp_path)]) == 0
    for name in ("LEADERBOARD.md", "leaderboard.json"):
        assert (tmp_path / name).read_text() == (out / name).read_text(), name
    (tmp_path / "bad.json").write_text('{"config": {}}')
    with pytest.raises(SystemExit):
        lb.main(["--render", str(tmp_path / "bad.json")])
    assert "bad.json: not a leaderboard.json" in capsys.readouterr().err
    old = json.loads((out / "leaderboard.json").read_text())  # as an earlier version wrote it
    del old["config"]["statistics"], old["paired"]
    old["entries"]["blind"]["suites"]["flat"]["success"]["ci95"] = [0.0, 0.0]
    (tmp_path / "old.json").write_text(json.dumps(old))
    upgraded = tmp_path / "upgraded"
    assert lb.main(["--render", str(tmp_path / "old.json"), "--out-dir", str(upgraded)]) == 0
    rebuilt = json.loads((upgraded / "leaderboard.json").read_text())
    assert rebuilt == json.loads((out / "leaderboard.json").read_text())  # recomputed, whole


def test_a_bad_board_overwrites_nothing(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A board that fails anywhere in its check leaves every old output as it was (the old
    --render wrote leaderboard.json before the markdown found a missing key)."""
    _, out, _ = tiny_board
    for name in files.OUTPUTS:
        (tmp_path / name).write_bytes((out / name).read_bytes())
    before = _snapshot(tmp_path)
    good = json.loads((out / "leaderboard.json").read_text())
    bad_boards = {
        "machine": lambda b: b["config"].pop("machine"),
        "missing suite 'sparse'": lambda b: b["entries"]["blind"]["suites"].pop("sparse"),
        "ci95 must be": lambda b: b["entries"]["random"]["suites"]["flat"]["speed"].update(
            ci95=[0.0]
        ),
        "'x' is not a number": lambda b: b["paired"]["entries"]["blind"]["flat"].update(mean="x"),
        "statistics": lambda b: b["config"].update(statistics="later"),
    }
    for i, (match, edit) in enumerate(bad_boards.items()):
        board = json.loads(json.dumps(good))
        edit(board)
        src = tmp_path.parent / f"bad{i}.json"
        src.write_text(json.dumps(board))
        with pytest.raises(SystemExit) as exit_:
            lb.main(["--render", str(src), "--out-dir", str(tmp_path)])
        assert exit_.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("python -m baselines.leaderboard: error: --render:"), err
        assert match in err, (match, err)
        assert _snapshot(tmp_path) == before, match  # no output touched, no temp file left


def _piece(board: dict, runs: dict, names: list[str], folder: Path, **config) -> Path:
    """A board of only ``names`` (as ``--only`` would make), written with its episodes."""
    cfg = {**board["config"], **config, "command": f"piece {' '.join(names)}"}
    part = files.rebuild(
        {"config": cfg, "entries": {n: board["entries"][n] for n in names}},
        {n: runs[n] for n in names},
    )
    files.write_board(part, folder, None, files.episodes_blob({n: runs[n] for n in names}))
    return folder / "leaderboard.json"


def test_merging_the_pieces_of_a_board_gives_the_board_back(
    tiny_board: tuple[Path, Path, str], tmp_path: Path
) -> None:
    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    runs = files.load_episodes_beside(board, out / "leaderboard.json")
    assert runs is not None
    learned = ["ppo_foothold", "ppo_amplitude", "ppo_scratch"]
    first = _piece(board, runs, learned, tmp_path / "a", wall_time_s=10.0)
    rest = [n for n in ENTRIES if n not in learned]
    second = _piece(board, runs, rest, tmp_path / "b", wall_time_s=5.0)
    assert json.loads(first.read_text())["paired"]["entries"] == {}  # no baseline in it
    merged_dir = tmp_path / "merged"
    argv = ["--merge", str(first), str(second), "--out-dir", str(merged_dir)]
    assert lb.main(argv) == 0
    got = json.loads((merged_dir / "leaderboard.json").read_text())
    assert list(got["entries"]) == ENTRIES  # the board's order, whichever piece came first
    assert got["entries"] == board["entries"] and got["paired"] == board["paired"]
    cfg = got["config"]
    assert cfg["wall_time_s"] == 15.0 and [p["entries"] for p in cfg["pieces"]] == [learned, rest]
    assert cfg["command"].startswith("python -m baselines.leaderboard --merge")
    assert "runs_dir" not in cfg and cfg["suite_episodes"] == board["config"]["suite_episodes"]
    md = (merged_dir / "LEADERBOARD.md").read_text()
    assert "merged from 2 boards, each made by:" in md
    assert "`ppo_foothold`, `ppo_amplitude`, `ppo_scratch`: `piece ppo_foothold" in md
    assert (merged_dir / files.EPISODES_FILE).is_file()
    # the merged board renders to itself, from its own episodes
    again = tmp_path / "again"
    assert lb.main(["--render", str(merged_dir / "leaderboard.json"), "--out-dir", str(again)]) == 0
    for name in ("leaderboard.json", "LEADERBOARD.md"):
        assert (again / name).read_text() == (merged_dir / name).read_text(), name


def test_merge_refuses_pieces_that_measured_different_things(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    runs = files.load_episodes_beside(board, out / "leaderboard.json")
    assert runs is not None
    good = _piece(board, runs, ["scripted", "blind"], tmp_path / "good")
    other_code = json.loads(json.dumps(runs["random"]))
    other_code[0]["config"]["code_digest"] = "0" * 64

    def refused(second: Path, match: str, first: Path = good) -> None:
        before = sorted(p.name for p in tmp_path.iterdir())
        with pytest.raises(SystemExit) as exit_:
            lb.main(["--merge", str(first), str(second), "--out-dir", str(tmp_path / "out")])
        assert exit_.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("python -m baselines.leaderboard: error: --merge:"), err
        assert match in err, (match, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written

    refused(_piece(board, runs, ["blind"], tmp_path / "twice"), "entry 'blind' is in both")
    refused(
        _piece(board, runs, ["random"], tmp_path / "seeds", train_seeds=[0, 1]),
        "config.train_seeds=[0, 1] differs",
    )
    refused(
        _piece(board, {**runs, "random": other_code}, ["random"], tmp_path / "code"),
        "made by other code",
    )
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "leaderboard.json").write_text((tmp_path / "seeds" / "leaderboard.json").read_text())
    refused(alone / "leaderboard.json", "its episodes file is not beside it")
    with pytest.raises(SystemExit):
        lb.main(["--merge", str(good), "--out-dir", str(tmp_path / "out")])
    assert "--merge needs at least 2 boards, got 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        lb.main(["--merge", str(good), str(good), "--render", str(good), "--out-dir", "x"])
    assert "--merge and --render: give one of them" in capsys.readouterr().err


def test_a_bridge_admits_a_piece_of_other_code_only_with_identical_episodes(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--bridge ENTRY: a piece made by other code joins when its ENTRY ran every episode
    identically (the wall time aside); its copy of ENTRY is dropped. A merged board can be
    merged again, its pieces carried over."""
    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    runs = files.load_episodes_beside(board, out / "leaderboard.json")
    assert runs is not None
    first = _piece(board, runs, ["scripted", "blind"], tmp_path / "first")
    second = _piece(board, runs, ["random"], tmp_path / "second")
    step = tmp_path / "step"
    assert lb.main(["--merge", str(first), str(second), "--out-dir", str(step)]) == 0

    def new_code(changed: dict) -> dict:
        changed = json.loads(json.dumps(changed))
        for run in changed:
            run["config"]["code_digest"] = "f" * 64
            for e in run["episodes"]:
                e["wall_time"] = 123.0  # machine time: not compared
        return changed

    later = {
        **runs,
        "scripted": new_code(runs["scripted"]),
        "ppo_foothold": new_code(runs["ppo_foothold"]),
    }
    piece = _piece(board, later, ["scripted", "ppo_foothold"], tmp_path / "later")

    def refused(argv: list[str], match: str) -> None:
        with pytest.raises(SystemExit) as exit_:
            lb.main([*argv, "--out-dir", str(tmp_path / "refused")])
        assert exit_.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert match in err, (match, err)
        assert not (tmp_path / "refused").exists()

    merged_json = str(step / "leaderboard.json")
    refused(["--merge", merged_json, str(piece)], "--bridge ENTRY admits it")
    refused(["--merge", merged_json, str(piece), "--bridge", "random2"], "not an entry of")
    refused(["--bridge", "scripted"], "--bridge 'scripted' needs --merge")
    drifted = json.loads(json.dumps(later))
    drifted["scripted"][0]["episodes"][1]["distance"] += 1e-12
    bad = _piece(board, drifted, ["scripted", "ppo_foothold"], tmp_path / "drifted")
    refused(["--merge", merged_json, str(bad), "--bridge", "scripted"], "differs in 'distance'")

    done = tmp_path / "bridged"
    argv = ["--merge", merged_json, str(piece), "--bridge", "scripted", "--out-dir", str(done)]
    assert lb.main(argv) == 0
    got = json.loads((done / "leaderboard.json").read_text())
    assert list(got["entries"]) == ["scripted", "blind", "random", "ppo_foothold"]
    assert (
        got["entries"]["scripted"]
        == json.loads(step.joinpath("leaderboard.json").read_text())["entries"]["scripted"]
    )  # the first board's copy
    pieces = got["config"]["pieces"]
    assert [p["entries"] for p in pieces] == [
        ["scripted", "blind"],
        ["random"],
        ["scripted", "ppo_foothold"],
    ]
    n = sum(len(r["episodes"]) for r in runs["scripted"])
    assert pieces[2]["bridge"] == {"entry": "scripted", "identical_episodes": n}
    assert pieces[2]["code"] == f"code_digest {'f' * 64}" and "bridge" not in pieces[0]
    md = (done / "LEADERBOARD.md").read_text()
    assert "merged from 3 boards" in md and f"its `scripted` ran {n} episodes identical" in md
    again = tmp_path / "again"
    assert lb.main(["--render", str(done / "leaderboard.json"), "--out-dir", str(again)]) == 0
    assert (again / "LEADERBOARD.md").read_text() == md

    # The bridged board is a first board too: its code is that of its unbridged entries,
    # and a piece of a third code joins it through the same bridge.
    third = {**runs, "scripted": new_code(runs["scripted"])}
    third["ppo_amplitude"] = new_code(runs["ppo_amplitude"])
    for run in (*third["scripted"], *third["ppo_amplitude"]):
        run["config"]["code_digest"] = "e" * 64
    extra = _piece(board, third, ["scripted", "ppo_amplitude"], tmp_path / "third")
    final = tmp_path / "final"
    argv = [
        "--merge", str(done / "leaderboard.json"), str(extra), "--bridge", "scripted",
        "--out-dir", str(final),
    ]  # fmt: skip
    assert lb.main(argv) == 0
    got = json.loads((final / "leaderboard.json").read_text())
    assert list(got["entries"]) == ["scripted", "blind", "random", "ppo_foothold", "ppo_amplitude"]
    pieces = got["config"]["pieces"]
    assert pieces[-1]["code"] == f"code_digest {'e' * 64}"
    assert pieces[-1]["bridge"] == {"entry": "scripted", "identical_episodes": n}


def test_render_keeps_the_stored_figures_when_results_are_missing(
    tiny_board: tuple[Path, Path, str], tmp_path: Path
) -> None:
    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    board["entries"]["blind"]["policies"][0]["results"] = str(tmp_path / "gone.json")
    board["entries"]["random"]["suites"]["flat"]["success"]["mean"] = 0.123  # stored, kept
    (tmp_path / "moved.json").write_text(json.dumps(board, indent=2))
    with pytest.warns(UserWarning, match=r"gone\.json not found\); the stored figures are kept"):
        lb.main(["--render", str(tmp_path / "moved.json"), "--out-dir", str(tmp_path)])
    assert json.loads((tmp_path / "leaderboard.json").read_text()) == board
    assert "| random | 1 | flat | 12 [" in (tmp_path / "LEADERBOARD.md").read_text()


def test_a_board_written_meanwhile_is_not_overwritten(
    tiny_board: tuple[Path, Path, str], tmp_path: Path
) -> None:
    from baselines.results_io import WriteConflict

    _, out, _ = tiny_board
    board = json.loads((out / "leaderboard.json").read_text())
    expect = files.output_states(tmp_path)
    (tmp_path / "leaderboard.json").write_text("{}")  # another run finished first
    with pytest.raises(WriteConflict, match="another writer"):
        files.write_board(board, tmp_path, expect)
    assert (tmp_path / "leaderboard.json").read_text() == "{}"


def test_existing_runs_are_reused(
    tiny_board: tuple[Path, Path, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from train import ppo

    runs_dir, _, _ = tiny_board
    cfg = replace(entries.CONFIGS["small"], timesteps=64)
    entry = next(e for e in entries.BUILTIN_ENTRIES if e.name == "ppo_amplitude")

    def no_training(argv: list[str]) -> Path:
        raise AssertionError(f"trained again: {argv}")

    monkeypatch.setattr(ppo, "main", no_training)
    assert runs.ensure_runs(entry, cfg, runs_dir, skip_training=False, progress=False) == [
        (0, runs_dir / "ppo_amplitude__seed0" / "best" / "model.zip")
    ]
    final = replace(cfg, checkpoint="final")
    assert runs.ensure_runs(entry, final, runs_dir, skip_training=False, progress=False) == [
        (0, runs_dir / "ppo_amplitude__seed0" / "model.zip")
    ]
    other = replace(cfg, timesteps=65)  # a different config: would train, or with
    with pytest.warns(UserWarning, match="differs in timesteps"):  # --skip-training warn
        runs.ensure_runs(entry, other, runs_dir, skip_training=True, progress=False)
    missing = replace(cfg, train_seeds=(7,))
    with pytest.warns(UserWarning, match="no finished run"):
        assert runs.ensure_runs(entry, missing, runs_dir, skip_training=True, progress=False) == []


def test_an_interrupted_run_is_never_reused(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run folder whose config.json lacks ``finished`` (training interrupted, or still
    running) is trained again, and with --skip-training left out, never evaluated."""
    import shutil

    runs_dir, _, _ = tiny_board
    shutil.copytree(runs_dir / "ppo_amplitude__seed0", tmp_path / "ppo_amplitude__seed0")
    cfg_path = tmp_path / "ppo_amplitude__seed0" / "config.json"
    finished = cfg_path.read_text()
    cfg_json = json.loads(finished)
    del cfg_json["finished"], cfg_json["timesteps_done"]
    cfg_path.write_text(json.dumps(cfg_json))
    ok, why = runs.run_matches(cfg_path.parent, cfg_json["args"])
    assert not ok and why == "training did not finish (no 'finished' in its config.json)"

    cfg = replace(entries.CONFIGS["small"], timesteps=64)
    entry = next(e for e in entries.BUILTIN_ENTRIES if e.name == "ppo_amplitude")
    with pytest.warns(UserWarning, match="no finished run .*did not finish"):
        assert runs.ensure_runs(entry, cfg, tmp_path, skip_training=True, progress=False) == []
    trained: list[list[str]] = []

    def fake_training(argv: list[str]) -> str:  # what train.ppo leaves: a finished folder
        trained.append(argv)
        cfg_path.write_text(finished)
        return str(cfg_path.parent)

    monkeypatch.setattr(runs, "train_task", fake_training)
    got = runs.ensure_runs(entry, cfg, tmp_path, skip_training=False, progress=False)
    assert got == [(0, cfg_path.parent / "best" / "model.zip")]
    assert len(trained) == 1 and trained[0][trained[0].index("--out") + 1] == str(cfg_path.parent)


def test_a_run_of_other_code_is_not_reused(tiny_board: tuple[Path, Path, str]) -> None:
    """A run folder whose source_digest is not the current code's would be trained again."""
    from baselines.provenance import source_digest

    runs_dir, _, _ = tiny_board
    run_dir = runs_dir / "ppo_amplitude__seed0"
    cfg = json.loads((run_dir / "config.json").read_text())
    wanted = cfg["args"]
    assert cfg["source_digest"] == source_digest()
    assert runs.run_matches(run_dir, wanted, source_digest()) == (True, "matches")
    # the env processes' grouping does not make another run (the same weights)
    regrouped = {**wanted, "lockstep": wanted["lockstep"] + 3}
    assert runs.run_matches(run_dir, regrouped, source_digest()) == (True, "matches")
    assert not runs.run_matches(run_dir, {**wanted, "n_envs": 5}, source_digest())[0]
    ok, why = runs.run_matches(run_dir, wanted, "0" * 64)
    assert not ok and "source_digest" in why


def test_the_source_digest_follows_the_code(tmp_path: Path) -> None:
    from baselines.provenance import source_digest

    (tmp_path / "frog_env").mkdir()
    (tmp_path / "frog_env" / "a.py").write_text("x = 1\n")
    first = source_digest(tmp_path)
    assert source_digest(tmp_path) == first
    (tmp_path / "frog_env" / "a.py").write_text("x = 2\n")
    assert source_digest(tmp_path) != first


# --------------------------------------------------------------------------- two tracks


def test_episodes_are_per_suite_and_their_flags_are_checked(
    capsys: pytest.CaptureFixture[str],
) -> None:
    full = entries.CONFIGS["full"]
    n_of = full.suite_episodes()
    assert list(n_of) == [*entries.NOMINAL_BOARD_SUITES, *entries.ROBUST_NAMES]
    assert {n_of[s] for s in entries.NOMINAL_BOARD_SUITES} == {20}
    assert {n_of[s] for s in entries.ROBUST_NAMES} == {100}
    assert set(entries.ROBUST_NAMES) == {
        "payload", "slippery", "weak", "pushed", "miscalibrated", "robust",
    }  # fmt: skip
    for bad in ({"robust_episodes": 0}, {"episodes": True}, {"robust_episodes": 2.0}):
        with pytest.raises(ValueError, match=f"{next(iter(bad))}="):
            replace(full, **bad)
    args = lb.build_parser().parse_args(["--episodes", "7", "--robust-episodes", "9"])
    cfg = lb.resolve_config(args)
    assert cfg.episodes_of("dense") == 7 and cfg.episodes_of("pushed") == 9
    for bad in ("0", "x", "1.5"):
        with pytest.raises(SystemExit) as exit_:
            lb.build_parser().parse_args(["--robust-episodes", bad])
        assert exit_.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].startswith("python -m baselines.leaderboard: error: argument "), err
        assert f"--robust-episodes: {bad!r}" in err[-1] or bad in err[-1], err
    help_text = " ".join(lb.build_parser().format_help().split())
    assert lb.TRUST_PICKLE_HELP in help_text


# --------------------------------------------------------------------------- resuming


def _tiny_args(runs: Path, out: Path) -> list[str]:
    return [
        "--config", "small", "--only", "scripted", "random", "--suites", "flat", "robust",
        "--episodes", "2", "--robust-episodes", "3", "--max-time", "1", "--trust-pickle",
        "--runs-dir", str(runs), "--out-dir", str(out), "--no-progress",
    ]  # fmt: skip


def _without_timing(data: object) -> object:
    """``data`` without what differs between two runs of the same board: time stamps and
    wall times (and the episode file's hash, which covers the episodes' wall times)."""
    drop = {"created", "wall_time", "wall_time_s", "episodes_file"}
    if isinstance(data, dict):
        return {k: _without_timing(v) for k, v in data.items() if k not in drop}
    if isinstance(data, list):
        return [_without_timing(v) for v in data]
    return data


def test_an_interrupted_board_resumes_with_only_the_missing_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ctrl-C after 3 episodes: those 3 are kept; the rerun of the same command runs the
    other 7 and only them, and its board is the uninterrupted board (timings apart)."""
    import gzip

    from baselines import evaluate as ev
    from baselines.board import store

    real_episode, real_evaluate = ev.run_episode, store.evaluate
    calls: list[tuple[str, str, int]] = []
    stop_after: list[int] = []
    trusted: list[bool] = []

    def counted(env, policy, suite, index, split="test"):
        if stop_after and len(calls) == stop_after[0]:
            raise KeyboardInterrupt  # the Ctrl-C, during the 4th episode
        calls.append((policy.name, suite.name, index))
        return real_episode(env, policy, suite, index, split)

    def spied(*args, **kwargs):
        trusted.append(kwargs["trust_pickle"])
        return real_evaluate(*args, **kwargs)

    monkeypatch.setattr(ev, "run_episode", counted)
    monkeypatch.setattr(store, "evaluate", spied)
    runs, out = tmp_path / "runs", tmp_path / "out"
    assert lb.main(_tiny_args(runs, out)) == 0  # the uninterrupted board
    every = set(calls)
    assert len(calls) == len(every) == 2 * (2 + 3) and trusted and all(trusted)
    full = json.loads((out / "leaderboard.json").read_text())
    full_episodes = json.loads(gzip.decompress((out / files.EPISODES_FILE).read_bytes()))
    runs.rename(tmp_path / "runs_full")
    out.rename(tmp_path / "out_full")

    calls.clear()
    stop_after.append(3)
    assert lb.main(_tiny_args(runs, out)) == 130
    err = capsys.readouterr().err
    assert "interrupted; the finished episodes are kept in" in err
    assert "rerun the same command" in err and not any(out.iterdir())  # no output written
    first = list(calls)
    assert len(first) == 3
    stored = [p for p in (runs / "episodes").rglob("*.json")]
    assert sum(len(json.loads(p.read_text())["episodes"]) for p in stored) == 3

    calls.clear()
    stop_after.clear()
    assert lb.main(_tiny_args(runs, out)) == 0
    assert sorted(calls) == sorted(every - set(first))  # only the missing ones ran
    resumed = json.loads((out / "leaderboard.json").read_text())
    assert _without_timing(resumed) == _without_timing(full)
    resumed_episodes = json.loads(gzip.decompress((out / files.EPISODES_FILE).read_bytes()))
    assert _without_timing(resumed_episodes) == _without_timing(full_episodes)

    calls.clear()
    assert lb.main(_tiny_args(runs, out)) == 0 and calls == []  # all stored: nothing runs
    bad = sorted(stored)[0]
    bad.write_text("{not json")
    assert lb.main(_tiny_args(runs, out)) == 1
    assert "unreadable episode store file" in capsys.readouterr().err


def test_the_store_key_follows_the_code_and_the_model(tmp_path: Path) -> None:
    from baselines.board import store
    from baselines.suites import get_suite

    suite = store.suite_for("flat", 1.0)
    assert suite.max_time == 1.0 and get_suite("flat").max_time != 1.0
    a, b = store.EpisodeStore(tmp_path, code="a"), store.EpisodeStore(tmp_path, code="b")
    key = a.key("e", "seed0", "scripted", suite, "test")
    assert key["code_digest"] == "a" and key["model_digest"] == "builtin:scripted"
    assert a.path(key) != b.path(b.key("e", "seed0", "scripted", suite, "test"))
    assert a.path(key) != a.path(a.key("e", "seed0", "blind", suite, "test"))
    assert a.path(key) != a.path(a.key("e", "seed1", "scripted", suite, "test"))
    assert a.path(key) != a.path(a.key("e", "seed0", "scripted", get_suite("flat"), "test"))
    assert a.load(key) == ({}, None)
    ep = {"suite": "flat", "split": "test", "index": 4, "success": True, "speed": math.nan}
    a.save(key, {4: ep}, {"name": "e"})
    assert a.load(key) == ({4: {**ep, "speed": None}}, {"name": "e"})
    assert store._runs_of([0, 1, 2, 5, 6, 7, 9], 3) == [(0, 3), (5, 1), (6, 2), (9, 1)]
    fresh = {"flat": list(range(20)), "weak": list(range(100)), "pushed": list(range(100))}
    assert store.chunk_calls(fresh, 25) == [
        (0, 20, ["flat"]),
        (0, 25, ["weak", "pushed"]),
        (25, 25, ["weak", "pushed"]),
        (50, 25, ["weak", "pushed"]),
        (75, 25, ["weak", "pushed"]),
    ]  # one worker pool per window, not per suite
    assert store.chunk_calls({"flat": [3, 4], "weak": [3, 4, 30]}, 25) == [
        (3, 2, ["flat", "weak"]),
        (30, 1, ["weak"]),
    ]


# --------------------------------------------------------------------------- publishing


def test_published_models_load_and_the_board_renders_from_its_own_files(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--publish-models copies the safe files only, and they load; a board's episodes file
    beside it is enough for --render to recompute every figure."""
    import shutil

    from baselines import evaluate as ev
    from baselines.policies import load_policy

    runs_dir, _, _ = tiny_board
    calls: list[int] = []
    real_episode = ev.run_episode

    def counted(*args, **kwargs):
        calls.append(1)
        return real_episode(*args, **kwargs)

    monkeypatch.setattr(ev, "run_episode", counted)
    models, out = tmp_path / "models", tmp_path / "out"
    argv = [
        "--config", "small", "--timesteps", "64", "--runs-dir", str(runs_dir), "--skip-training",
        "--only", "scripted", "ppo_amplitude", "--out-dir", str(out), "--no-progress",
        "--publish-models", str(models),
    ]  # fmt: skip
    assert lb.main(argv) == 0
    assert calls == []  # the fixture's board stored every episode: nothing evaluated again
    folder = models / "ppo_amplitude__seed0"
    names = {p.name for p in folder.iterdir()}
    assert {"policy.json", "policy.pt", "config.json"} <= names
    assert not names & {"model.zip", "vecnormalize.pkl"}
    assert names <= {*publish.MODEL_FILES, publish.CURVE}
    run_dir = runs_dir / "ppo_amplitude__seed0"
    assert ("vecnormalize.npz" in names) == (run_dir / "best" / "vecnormalize.npz").is_file()
    assert ("learning_curve.csv" in names) == (run_dir / "learning_curve.csv").is_file()
    policy = load_policy(str(folder))
    assert policy.env_id == "frog_env/FrogCrossAmplitude-v0"
    board = json.loads((out / "leaderboard.json").read_text())
    assert board["entries"]["ppo_amplitude"]["policies"][0]["published"] == str(folder)

    moved = tmp_path / "committed"  # the board and its episodes, without the runs folder
    moved.mkdir()
    for name in ("leaderboard.json", files.EPISODES_FILE):
        shutil.copy(out / name, moved / name)
    for entry in board["entries"].values():
        for p in entry["policies"]:
            p["results"] = str(tmp_path / "gone.json")
    (moved / "leaderboard.json").write_text(json.dumps(board))
    again = tmp_path / "again"
    assert lb.main(["--render", str(moved / "leaderboard.json"), "--out-dir", str(again)]) == 0
    rebuilt = json.loads((again / "leaderboard.json").read_text())
    assert rebuilt["entries"] == board["entries"] and rebuilt["paired"] == board["paired"]
    assert (again / files.EPISODES_FILE).read_bytes() == (out / files.EPISODES_FILE).read_bytes()


def test_the_board_reevaluates_published_models_without_training(
    tiny_board: tuple[Path, Path, str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """--models DIR: the learned entries' published models are evaluated as they are (the
    same episodes as the board that trained them); a seed with none there is trained."""
    runs_dir, out, _ = tiny_board
    models = tmp_path / "models"
    publish.publish_model(str(runs_dir / "ppo_amplitude__seed0" / "best" / "model.zip"),
                          models / "ppo_amplitude__seed0")  # fmt: skip
    trained: list[tuple[str, tuple[int, ...]]] = []

    def no_training(entry, cfg, *args):
        trained.append((entry.name, cfg.train_seeds))
        return []

    monkeypatch.setattr(lb, "ensure_runs", no_training)
    new_out = tmp_path / "out"
    argv = [
        "--config", "small", "--timesteps", "64", "--runs-dir", str(tmp_path / "runs"),
        "--only", "scripted", "ppo_amplitude", "--out-dir", str(new_out), "--no-progress",
        "--models", str(models),
    ]  # fmt: skip
    assert lb.main(argv) == 0 and trained == []
    got = json.loads((new_out / "leaderboard.json").read_text())["entries"]["ppo_amplitude"]
    want = json.loads((out / "leaderboard.json").read_text())["entries"]["ppo_amplitude"]
    assert got["policies"][0]["spec"] == str(models / "ppo_amplitude__seed0")
    assert got["suites"] == want["suites"]  # the same model, the same episodes
    argv[argv.index("--timesteps") + 1] = "128"  # a board that would train it otherwise
    with pytest.warns(UserWarning, match="was trained with other arguments .*timesteps=64"):
        assert lb.main([*argv, "--train-seeds", "0", "1", "--out-dir", str(tmp_path / "o2")]) == 0
    assert trained == [("ppo_amplitude", (1,))]  # only the seed without a published model
    (models / "ppo_amplitude__seed0" / "config.json").write_text("{not json")
    with pytest.raises(SystemExit):
        lb.main(argv)
    assert "--models: " in capsys.readouterr().err
    with pytest.raises(SystemExit):
        lb.main([*argv[:-1], str(tmp_path / "none")])
    err = capsys.readouterr().err
    assert "--models: " in err and "no such directory" in err


def test_a_pickle_only_model_needs_trust_pickle(
    tiny_board: tuple[Path, Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An entry whose model exists only as SB3's pickles is refused before any work, and
    with --trust-pickle loaded and evaluated (in the evaluation's workers too)."""
    import shutil

    runs_dir, _, _ = tiny_board
    run = tmp_path / "pickled"
    shutil.copytree(runs_dir / "ppo_amplitude__seed0" / "best", run)
    for name in ("policy.json", "policy.pt", "vecnormalize.npz"):
        (run / name).unlink(missing_ok=True)
    argv = [
        "--config", "small", "--only", "scripted", "--entry", f"mine={run / 'model.zip'}",
        "--suites", "flat", "--max-time", "1", "--runs-dir", str(tmp_path / "runs"),
        "--out-dir", str(tmp_path / "out"), "--no-progress",
    ]  # fmt: skip
    with pytest.raises(SystemExit) as exit_:
        lb.main(argv)
    assert exit_.value.code == 2 and "--trust-pickle" in capsys.readouterr().err
    assert lb.main([*argv, "--trust-pickle"]) == 0
    board = json.loads((tmp_path / "out" / "leaderboard.json").read_text())
    assert board["entries"]["mine"]["suites"]["flat"]["success"]["n_episodes"] == 1


def test_the_committed_board_renders_to_itself(tmp_path: Path) -> None:
    """The published board (LEADERBOARD.md, leaderboard.json, its episodes) is what its own
    episodes give: --render rewrites it byte for byte, so no figure on it was edited by
    hand or left stale by a later merge; a bridged piece's evidence covers its entry's
    every episode."""
    assert lb.main(["--render", str(ROOT / "leaderboard.json"), "--out-dir", str(tmp_path)]) == 0
    for name in ("LEADERBOARD.md", "leaderboard.json", files.EPISODES_FILE):
        assert (tmp_path / name).read_bytes() == (ROOT / name).read_bytes(), name
    board = json.loads((ROOT / "leaderboard.json").read_text("utf-8"))
    episodes = files.load_episodes_beside(board, ROOT / "leaderboard.json")
    assert episodes is not None
    for piece in board["config"].get("pieces", []):
        if piece.get("bridge"):
            entry = piece["bridge"]["entry"]
            n = sum(len(run["episodes"]) for run in episodes[entry])
            assert piece["bridge"]["identical_episodes"] == n
