"""The ``roomflow validate`` command line: parsing and a bad-input message (no solver run)."""

from __future__ import annotations

import pytest

from roomflow.core.cli import build_parser, main


def test_validate_commands_parse():
    parser = build_parser()
    args = parser.parse_args(["validate", "annex20", "--out", "x", "--mesh", "coarse", "--inlet-tu", "0.04"])
    assert args.mesh == "coarse" and args.inlet_tu == 0.04 and callable(args.func)
    args = parser.parse_args(["validate", "turbulence", "--scene", "s.json", "--out", "o", "--models", "kEpsilon"])
    assert args.models == ["kEpsilon"] and args.preset == "coarse"
    with pytest.raises(SystemExit):
        parser.parse_args(["validate", "annex20", "--out", "x", "--mesh", "huge"])


def test_turbulence_with_a_missing_scene_is_one_clear_error(tmp_path, capsys):
    code = main(["validate", "turbulence", "--scene", str(tmp_path / "nope.json"), "--out", str(tmp_path / "o")])
    assert code != 0
    assert "nope.json" in capsys.readouterr().err
