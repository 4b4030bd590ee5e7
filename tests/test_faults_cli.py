"""The fault matrix of ``python -m baselines.evaluate``: every bad argument is refused before
any episode runs, with argparse's one ``error:`` line naming the argument and the value, exit
status 2, no traceback and no results file.

Run in-process through ``main(argv)`` (fast); a few cases again in a subprocess, to show what
a user sees.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines.evaluate import main  # noqa: E402
from frog_env.terrain import Layout  # noqa: E402

Case = tuple[str, Callable[[Path], list[str]], str]


def _file(tmp: Path, name: str, data: bytes | str) -> str:
    path = tmp / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
    return str(path)


def _layout(tmp: Path) -> str:
    path = tmp / "ok.json"
    Layout(goal_x=1.0, mode="mark").to_json(path)
    return str(path)


def _results(tmp: Path, partial: bool, **config: object) -> str:
    """A results file with no episodes: enough for the checks that come before a run."""
    data = {"policy": {}, "config": {"partial": partial, **config}, "episodes": [], "summary": {}}
    return _file(tmp, f"res_{partial}.json", json.dumps(data))


def _partial_of_one_layout(tmp: Path, index: object) -> dict[str, object]:
    """The partial file of ``--layout ok.json`` (one episode, missing) with one episode
    of layout index ``index`` added, as a hand-edited file might have it."""
    from baselines.evaluate import _results, plan_run
    from baselines.suites import layout_files_suite

    plan = plan_run("scripted", [layout_files_suite([_layout(tmp)])])
    data = _results(plan, {}, 1, "process", 0.0)
    data["episodes"] = [{"suite": "layouts", "index": index}]
    return json.loads(json.dumps(data, default=str))


CASES: list[Case] = [
    # --out
    ("out is a directory", lambda t: ["--out", str(t)], r"argument --out: '.*' is a directory"),
    (
        "out below a file",
        lambda t: ["--out", _file(t, "f.txt", "x") + "/r.json"],
        r"argument --out: '.*f\.txt/r\.json': '.*f\.txt' is not a directory",
    ),
    (
        "out where no file can be made",
        lambda t: ["--out", "/proc/r.json"],
        r"argument --out: '/proc/r\.json': cannot create a file in '/proc'",
    ),
    (
        "plot dir where no file can be made",
        lambda t: ["--plot", "--plot-dir", "/proc/plots"],
        r"argument --plot-dir: '/proc/plots': cannot create a file in '/proc'",
    ),
    (
        "resume target is a directory",
        lambda t: ["--resume", str(t)],
        r"argument --resume: '.*' is a directory",
    ),
    # --plot-episode, --plot-dir
    (
        "plot episode out of range",
        lambda t: ["--suite", "flat", "--episodes", "2", "--plot", "--plot-episode", "2"],
        r"--plot-episode 2 out of range: the run has episodes 0-1",
    ),
    (
        "plot episode negative",
        lambda t: ["--plot", "--plot-episode", "-1"],
        r"argument --plot-episode: '-1' must be in \[0, ",
    ),
    (
        "plot episode without --plot",
        lambda t: ["--plot-episode", "1"],
        r"--plot-episode 1 needs --plot or --video",
    ),
    (
        "plot dir is a file",
        lambda t: ["--plot", "--plot-dir", _file(t, "p.txt", "x")],
        r"argument --plot-dir: '.*p\.txt' is a file, not a directory",
    ),
    # --layout
    (
        "layout missing",
        lambda t: ["--layout", str(t / "nope.json")],
        r"argument --layout: '.*nope\.json': no such file",
    ),
    ("layout is a directory", lambda t: ["--layout", str(t)], r"argument --layout: '.*' is a dir"),
    (
        "layout not UTF-8",
        lambda t: ["--layout", _file(t, "latin.json", b'{"mode": "m\xe4rk"}')],
        r"argument --layout: '.*latin\.json' is not UTF-8 text",
    ),
    (
        "layout not JSON",
        lambda t: ["--layout", _file(t, "broken.json", '{"version": 1,')],
        r"--layout: .*broken\.json: invalid JSON",
    ),
    (
        "layout not an object",
        lambda t: ["--layout", _file(t, "list.json", "[1, 2]")],
        r"--layout: .*list\.json: layout must be a JSON object, got \[1, 2\]",
    ),
    (
        "layout missing a key",
        lambda t: ["--layout", _file(t, "partial.json", '{"version": 1}')],
        r"--layout: .*partial\.json: layout: missing key 'goal_x'",
    ),
    (
        "second layout bad",
        lambda t: ["--layout", _layout(t), _file(t, "b.json", "{}")],
        r"--layout: .*b\.json: layout: missing key",
    ),
    # --resume
    (
        "resume missing",
        lambda t: ["--resume", str(t / "gone.json")],
        r"argument --resume: '.*gone\.json': no such file",
    ),
    (
        "resume not results",
        lambda t: ["--resume", _file(t, "other.json", '{"a": 1}')],
        r"--resume '.*other\.json': .*not a baselines\.evaluate results file",
    ),
    (
        "resume not JSON",
        lambda t: ["--resume", _file(t, "half.json", '{"episodes": [')],
        r"--resume '.*half\.json': .*cannot read results",
    ),
    (
        "resume a complete file",
        lambda t: ["--resume", _results(t, partial=False)],
        r"--resume '.*res_False\.json': not a partial results file",
    ),
    (
        "resume another run",
        lambda t: ["--episodes", "3", "--resume", _results(t, partial=True)],
        r"--resume '.*res_True\.json': recorded with other flags: policy\.name is "
        r"'<absent>' in the file, 'scripted' here",
    ),
    (
        "resume nested too deeply",
        lambda t: ["--resume", _file(t, "deep.json", "[" * 100_000 + "]" * 100_000)],
        r"--resume '.*deep\.json': JSON nested too deeply",
    ),
    (
        "resume episode index not an int",
        lambda t: [
            "--layout",
            _layout(t),
            "--resume",
            _file(t, "idx.json", json.dumps(_partial_of_one_layout(t, index=0.0))),
        ],
        r"--resume '.*idx\.json': episode \('layouts', 0\.0\): index 0\.0 is not an int",
    ),
    # --suite, --policy, --split, --name
    ("empty name", lambda t: ["--name", " "], r"--name ' ' is empty"),
    (
        "unknown suite",
        lambda t: ["--suite", "flat", "mud"],
        r"argument --suite: invalid choice: 'mud'",
    ),
    ("duplicate suite", lambda t: ["--suite", "flat", "flat"], r"--suite: duplicate suites"),
    (
        "unknown policy",
        lambda t: ["--policy", "nonsense"],
        r"--policy 'nonsense': 'nonsense': unknown policy",
    ),
    ("unknown split", lambda t: ["--split", "dev"], r"argument --split: invalid choice: 'dev'"),
    # counts: bools, floats, negatives, absurdly large
    ("episodes zero", lambda t: ["--episodes", "0"], r"argument --episodes: '0' must be in \[1, "),
    (
        "episodes negative",
        lambda t: ["--episodes", "-3"],
        r"argument --episodes: '-3' must be in \[1, ",
    ),
    ("episodes bool", lambda t: ["--episodes", "True"], r"argument --episodes: 'True' is not an "),
    ("episodes float", lambda t: ["--episodes", "2.5"], r"argument --episodes: '2\.5' is not an "),
    (
        "episodes huge",
        lambda t: ["--episodes", "10000000"],
        r"argument --episodes: '10000000' must be in \[1, 100000\]",
    ),
    ("seed negative", lambda t: ["--seed", "-1"], r"argument --seed: '-1' must be in \[0, "),
    (
        "seed huge",
        lambda t: ["--seed", str(2**64)],
        r"argument --seed: '18446744073709551616' must be in \[0, 4294967295\]",
    ),
    ("seed hex", lambda t: ["--seed", "0x10"], r"argument --seed: '0x10' is not an integer"),
    ("workers zero", lambda t: ["--workers", "0"], r"argument --workers: '0' must be in \[1, "),
    ("workers bool", lambda t: ["--workers", "false"], r"argument --workers: 'false' is not an "),
    (
        "workers huge",
        lambda t: ["--workers", "100000"],
        r"argument --workers: '100000' must be in \[1, 1024\]",
    ),
    ("robots zero", lambda t: ["--robots", "0"], r"argument --robots: '0' must be in \[1, 64\]"),
    ("robots float", lambda t: ["--robots", "2.5"], r"argument --robots: '2\.5' is not an "),
    ("max time zero", lambda t: ["--max-time", "0"], r"argument --max-time: '0' must be in \(0, "),
    ("max time nan", lambda t: ["--max-time", "nan"], r"argument --max-time: 'nan' must be in "),
    ("max time inf", lambda t: ["--max-time", "inf"], r"argument --max-time: 'inf' must be in "),
    ("max time text", lambda t: ["--max-time", "ten"], r"argument --max-time: 'ten' is not a "),
    # the pool
    (
        "unknown backend",
        lambda t: ["--backend", "spark"],
        r"argument --backend: invalid choice: 'spark'",
    ),
    (
        "ray address without ray",
        lambda t: ["--ray-address", "10.0.0.1:6379"],
        r"--ray-address '10\.0\.0\.1:6379' needs --backend ray",
    ),
]


def _error_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert lines, "no error message"
    return lines[-1]


@pytest.mark.parametrize(("case", "argv", "pattern"), CASES, ids=[c[0] for c in CASES])
def test_bad_argument_is_one_error_line_before_any_episode(
    case: str,
    argv: Callable[[Path], list[str]],
    pattern: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import baselines.evaluate as ev

    def no_run(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"{case}: an episode ran")

    monkeypatch.setattr(ev, "run_plan", no_run)
    folder = tmp_path / "in"
    folder.mkdir()
    args = argv(folder)
    if "--out" not in args and "--resume" not in args:
        args += ["--out", str(tmp_path / "out.json")]
    assert main([*args, "--no-progress"]) == 2
    err = capsys.readouterr().err
    line = _error_line(err)
    assert line.startswith("python -m baselines.evaluate: error: "), line
    assert re.search(pattern, line), line
    assert "Traceback" not in err
    assert not (tmp_path / "out.json").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_out_in_a_read_only_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["--out", str(locked / "r.json"), "--no-progress"]) == 2
    finally:
        locked.chmod(0o700)
    assert re.search(
        r"argument --out: '.*r\.json': '.*locked' is not writable", capsys.readouterr().err
    )


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["--episodes", "true"], r"argument --episodes: 'true' is not an integer"),
        (["--layout", "/"], r"argument --layout: '/' is a directory"),
        (["--suite", "flat", "--episodes", "1", "--plot", "--plot-episode", "7"], r"out of range"),
    ],
    ids=["bool episodes", "directory layout", "plot episode"],
)
def test_the_user_sees_one_line_and_no_traceback(
    argv: list[str], pattern: str, tmp_path: Path
) -> None:
    cmd = [sys.executable, "-m", "baselines.evaluate", *argv, "--out", str(tmp_path / "r.json")]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert re.search(pattern, _error_line(proc.stderr))
    assert proc.stdout == "" and not (tmp_path / "r.json").exists()
