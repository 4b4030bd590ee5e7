"""The package list of pyproject.toml names every folder of frog_env that holds code or
assets, so a non-editable ``pip install .`` installs all of them."""

from __future__ import annotations

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")
ROOT = Path(__file__).resolve().parents[1]


def test_every_frog_env_folder_is_a_listed_package() -> None:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(cfg["tool"]["setuptools"]["packages"])
    folders = {
        ".".join(p.relative_to(ROOT).parts)
        for p in [ROOT / "frog_env", *(ROOT / "frog_env").rglob("*")]
        if p.is_dir()
        and p.name != "__pycache__"
        and any(f.suffix in (".py", ".xml") for f in p.iterdir())
    }
    assert folders == listed
