"""Trajectory CSV: lossless round trip and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from nurbsplan.errors import InvalidInputError
from nurbsplan.io.trajectory_csv import format_columns, read_columns, read_joint_csv


def test_round_trip_is_bit_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    t = np.arange(50) * 1e-3
    columns = {"t_s": t} | {f"q{i}_deg": rng.normal(size=50) * 100 for i in range(1, 7)}
    path = tmp_path / "traj.csv"
    path.write_text(format_columns(columns))
    back = read_columns(path)
    assert list(back) == list(columns)
    for name in columns:
        assert_array_equal(back[name], columns[name])
    t2, q, _ = read_joint_csv(path)
    assert_array_equal(t2, t)
    assert_array_equal(q[:, 2], np.radians(columns["q3_deg"]))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty file"),
        ("t_s,q1_deg\n0,1\n", "missing column(s) q2_deg"),
        ("t_s,q1_deg,q1_deg\n", "appears twice"),
        ("a,b\n1,2\n3\n", "row 3 has 1 fields; expected 2"),
        ("a,b\n1,x\n", "row 2, column 'b' = 'x': expected a number"),
        ("a,b\n1,nan\n", "row 2, column 'b' = 'nan': expected a finite number"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InvalidInputError) as info:
        read_joint_csv(path)
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_times_must_increase(tmp_path: Path) -> None:
    header = "t_s," + ",".join(f"q{i}_deg" for i in range(1, 7))
    rows = ["0" + ",0" * 6, "0.001" + ",0" * 6, "0.001" + ",0" * 6, "0.003" + ",0" * 6]
    path = tmp_path / "t.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    with pytest.raises(InvalidInputError, match="row 4, column 't_s'.*increasing"):
        read_joint_csv(path)
