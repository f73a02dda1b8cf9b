"""Command-line framework: dispatch, exit codes and one-line errors."""

from __future__ import annotations

import pytest

from nurbsplan import InvalidInputError, NurbsplanError, __version__
from nurbsplan.cli import build_parser, main


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage" in capsys.readouterr().err.lower()


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_unknown_command_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["no-such-command"]) == 2


def test_invalid_input_error_is_a_value_error() -> None:
    assert issubclass(InvalidInputError, ValueError)
    assert issubclass(InvalidInputError, NurbsplanError)


def test_parser_builds() -> None:
    assert build_parser().prog == "nurbsplan"
