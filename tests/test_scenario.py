"""Scenarios from job files: a user's URDF read once, its errors named after the job."""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from nurbsplan.errors import InvalidInputError
from nurbsplan.jobs import load_job
from nurbsplan.robot.model import kr16_2, pinocchio_model
from nurbsplan.scenario import robot_from_job
from test_adversarial import _urdf_job


def test_a_user_urdf_job_builds_the_same_kinematics_as_the_preset(tmp_path: Path) -> None:
    shipped = resources.files("nurbsplan.robot") / "data" / "kr16_2.urdf"
    with resources.as_file(shipped) as source:
        shutil.copy(source, tmp_path / "kr16.urdf")
    preset = kr16_2()
    o = preset.opw
    lengths = "\n".join(f"{k}_mm = {getattr(o, k) * 1e3!r}"
                        for k in ("a1", "a2", "b", "c1", "c2", "c3", "c4"))
    job = tmp_path / "job.toml"
    job.write_text(f"""[robot]
urdf = "kr16.urdf"
[robot.opw]
{lengths}
offsets_deg = {np.degrees(o.offsets).tolist()!r}
sign_corrections = {[int(v) for v in o.sign_corrections]!r}
[robot.limits]
acceleration_deg_s2 = 100
jerk_deg_s3 = 1000
""")
    robot = robot_from_job(load_job(job))
    assert robot.urdf_path is not None and robot.urdf_path.endswith("kr16.urdf")
    import pinocchio as pin

    mine, theirs = pinocchio_model(robot), pinocchio_model(preset)
    d_mine, d_theirs = mine.createData(), theirs.createData()
    for q in np.random.default_rng(1).uniform(-1.0, 1.0, size=(20, 6)):
        pin.framesForwardKinematics(mine, d_mine, q)
        pin.framesForwardKinematics(theirs, d_theirs, q)
        a = d_mine.oMf[mine.getFrameId(robot.tool_frame)]
        b = d_theirs.oMf[theirs.getFrameId(preset.tool_frame)]
        assert_allclose(a.homogeneous, b.homogeneous, rtol=0, atol=1e-12)
    assert_allclose(robot.opw.a2, preset.opw.a2, rtol=0, atol=1e-12)
    assert_allclose(robot.limits.velocity, preset.limits.velocity, rtol=1e-9)  # from <limit>


def test_a_urdf_that_is_not_utf8_is_named_with_the_job(tmp_path: Path) -> None:
    (tmp_path / "latin.urdf").write_bytes(b"<robot name='r\xe9'><link name='a'/></robot>")
    job = load_job(_urdf_job(tmp_path, "latin.urdf"))
    with pytest.raises(InvalidInputError,
                       match=r"job.toml: robot.urdf: .*latin.urdf: not UTF-8 text \(byte 14\)"):
        robot_from_job(job)
