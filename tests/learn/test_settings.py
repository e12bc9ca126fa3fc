"""LearnSettings: one declaration per setting, checked when made, shared with learn's flags."""

from __future__ import annotations

from dataclasses import replace

import pytest
from typer.testing import CliRunner

from cli.main import app
from topgrasp.errors import ConfigError
from topgrasp.learn.settings import TRAINING, LearnSettings, check
from topgrasp.options import build


def test_a_bad_setting_names_itself_and_the_cli_names_its_flag():
    with pytest.raises(ConfigError) as e:
        LearnSettings(folds=1)
    assert str(e.value) == "folds 1: must be an integer in [2, inf)"
    assert str(e.value.named({"folds": "--folds"})) == "--folds 1: must be an integer in [2, inf)"
    with pytest.raises(ConfigError, match="^orientation sign-free works on planar"):
        replace(TRAINING, features="ellipsoid")
    with pytest.raises(ConfigError, match="^orientation oracle: it reads the label"):
        check({"orientation": "oracle"}, training=True)
    result = CliRunner().invoke(app, ["learn", "cv", "nowhere", "--k", "2"])
    assert result.exit_code == 2
    assert result.stderr == "topgrasp: --k 2: must be an integer in [3, inf)\n"


def test_settings_load_from_a_mapping_as_stage_options_do():
    """What a YAML section would hold: the option machinery builds and checks it."""
    assert build(LearnSettings, "learn", {"model": "lwr", "tau": 0.5}) == LearnSettings(
        model="lwr", tau=0.5
    )
    with pytest.raises(ConfigError, match="unknown option 'k'; valid options: features"):
        build(LearnSettings, "learn", {"k": 3})


def test_every_default_is_allowed():
    from dataclasses import asdict

    from topgrasp.options import check_value, fields_of

    for name, default, base, optional, constraint in fields_of(LearnSettings):
        assert check_value("learn", name, default, base, optional, constraint) == default
    check(asdict(LearnSettings()), training=True)


def test_the_flags_defaults_are_the_settings():
    defaults = {p.name: p.default for p in _params("cv")}
    assert {
        k: defaults[k]
        for k in (
            "features",
            "model",
            "weights",
            "orientation",
            "folds",
            "neighbours",
            "tau",
            "boundary_k",
            "seed",
        )
    } == LearnSettings().__dict__
    trained = {p.name: p.default for p in _params("train")}
    assert (trained["model"], trained["weights"], trained["orientation"]) == (
        TRAINING.model,
        TRAINING.weights,
        TRAINING.orientation,
    )


def _params(name: str):
    import typer.main

    group = typer.main.get_command(app)
    return group.get_command(None, "learn").get_command(None, name).params
