"""Atomic output folders: nothing partial, nothing emptied, nothing outside."""

from __future__ import annotations

from pathlib import Path

import pytest

from nurbsplan.errors import InvalidInputError
from nurbsplan.io.outputs import OutputFolder


def test_files_appear_only_on_commit(tmp_path: Path) -> None:
    target = tmp_path / "out"
    with OutputFolder(target) as out:
        out.write_text("a.txt", "hello")
        out.write_json("b.json", {"x": 1})
        assert not target.exists()
    assert sorted(p.name for p in target.iterdir()) == ["a.txt", "b.json"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.partial")]


def test_failure_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out"
    with pytest.raises(RuntimeError), OutputFolder(target) as out:
        out.write_text("a.txt", "hello")
        raise RuntimeError("interrupted")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_existing_folder_is_never_emptied(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "mine.txt").write_text("keep me")
    (target / "a.txt").write_text("old")
    with OutputFolder(target) as out:
        out.write_text("a.txt", "new")
    assert (target / "mine.txt").read_text() == "keep me"
    assert (target / "a.txt").read_text() == "new"


@pytest.mark.parametrize("name", ["../evil.txt", "sub/x.txt", "", ".."])
def test_names_are_confined(tmp_path: Path, name: str) -> None:
    out = OutputFolder(tmp_path / "out")
    try:
        with pytest.raises(InvalidInputError, match="plain file name"):
            out.path(name)
    finally:
        out.discard()


def test_json_refuses_nan(tmp_path: Path) -> None:
    with pytest.raises(ValueError), OutputFolder(tmp_path / "out") as out:
        out.write_json("s.json", {"x": float("nan")})
    assert not (tmp_path / "out").exists()


def test_target_that_is_a_file(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(InvalidInputError, match="not a folder"):
        OutputFolder(tmp_path / "f")
