"""The shared input-file checks (nurbsplan.io.files) and that every reader goes through them."""

from __future__ import annotations

from pathlib import Path

import pytest

from nurbsplan.errors import InvalidInputError
from nurbsplan.io.files import check_input_file, read_text_file
from nurbsplan.robot.model import MAX_URDF_BYTES, load_robot
from test_adversarial import _sparse


def test_folder_missing_and_oversized_files_are_named(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match=r": is a folder; expected a job file$"):
        check_input_file(tmp_path, "job file", 10)
    with pytest.raises(InvalidInputError, match=r"absent.toml: no such curve file$"):
        check_input_file(tmp_path / "absent.toml", "curve file", 10)
    big = _sparse(tmp_path / "big.csv", 11)
    with pytest.raises(InvalidInputError,
                       match=r"big.csv: the file has 11 bytes; expected at most 10$"):
        check_input_file(big, "trajectory file", 10)
    assert check_input_file(big, "trajectory file", 11) == 11


def test_text_is_utf8_or_the_first_bad_byte_is_named(tmp_path: Path) -> None:
    good = tmp_path / "good.toml"
    good.write_bytes("name = \"Fräsbahn\"\n".encode())
    assert read_text_file(good, "job file", 1 << 10) == "name = \"Fräsbahn\"\n"
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"name = \"\xff\"\n")
    with pytest.raises(InvalidInputError, match=r"bad.toml: not UTF-8 text \(byte 8\)$"):
        read_text_file(bad, "job file", 1 << 10)


def test_the_python_api_refuses_an_oversized_urdf_before_reading_it(tmp_path: Path) -> None:
    # Before the shared reader, load_robot read any URDF whole (docs/reliability.md).
    big = _sparse(tmp_path / "big.urdf", MAX_URDF_BYTES + 1)
    with pytest.raises(InvalidInputError, match=rf"has {MAX_URDF_BYTES + 1} bytes"):
        load_robot(big, {}, {})
