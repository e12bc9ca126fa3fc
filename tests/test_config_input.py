"""Hostile and unusual YAML configs and --set values (issue 10): each is a ConfigError naming
the file or the option, at once, never a traceback or a value printed whole."""

from __future__ import annotations

import time
import tracemalloc

import pytest

from topgrasp.config import parse_override, resolve
from topgrasp.errors import ConfigError


def laughs(levels: int = 9) -> str:
    """A 'billion laughs': `levels` lists of nine aliases of the one before, 9**levels items."""
    parts = ["&a0 [lol,lol,lol,lol,lol,lol,lol,lol,lol]"]
    for i in range(1, levels):
        parts.append(f"&a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]")
    return "[" + ", ".join(parts) + "]"


def refused(path_or_none, overrides=(), *words: str) -> str:
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(ConfigError) as e:
            resolve(path_or_none, list(overrides))
        elapsed, peak = time.perf_counter() - start, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(e.value)
    assert "\n" not in message and len(message) < 400, message
    for w in words:
        assert w in message, message
    # PyYAML's scanner looks up to 1024 characters ahead: ~0.7 s on 100k '[' (3 s traced)
    assert elapsed < 10 and peak < 50 * 2**20, (elapsed, peak)
    return message


def test_billion_laughs_under_seed_is_refused_at_once(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(f"seed: {laughs()}\n")
    assert path.stat().st_size < 420
    refused(path, (), f"{path}: YAML of more than 100000 values")
    refused(None, [f"seed={laughs()}"], "overrides", "more than 100000 values")


@pytest.mark.parametrize(
    "text",
    [
        "robot: {sensor_to_robot: &a [*a, *a]}\n",
        "seed: &a [*a]\n",
        "table: &t {distance_threshold: *t}\n",
    ],
)
def test_a_value_that_holds_itself_is_refused(tmp_path, text):
    # the first spun in numpy (the rigid transform check) until the kernel killed it
    path = tmp_path / "self.yaml"
    path.write_text(text)
    refused(path, (), f"{path}: YAML alias *", "inside what it names")


def test_a_few_aliases_are_still_fine(tmp_path):
    path = tmp_path / "alias.yaml"
    path.write_text(
        "table: &t {distance_threshold: 0.02}\ntop_surface: {threshold: 0.003}\n"
        "seed: 3\nhull: {backend: pcl, radius: 0.01}\n"
    )
    assert resolve(path)["table"].distance_threshold == 0.02
    # a short list of aliases as a value: refused for its type, the message cut short
    message = refused(None, [f"seed={laughs(4)}"], "'seed' must be an integer", "...")
    assert len(message) < 200


@pytest.mark.parametrize(
    "text",
    [
        "seed: " + "[" * 100_000 + "]" * 100_000,
        "table:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 150)),
    ],
)
def test_deep_yaml_is_refused_naming_the_file(tmp_path, text):
    path = tmp_path / "deep.yaml"
    path.write_text(text)
    refused(path, (), f"{path}: YAML nested more than 100 deep")


def test_deep_override_is_refused():
    refused(None, ["seed=" + "[" * 1000 + "]" * 1000], "overrides", "nested more than 100 deep")


@pytest.mark.parametrize(
    "text, key",
    [
        ("seed: 1\nseed: 2\n", "'seed'"),
        (
            "table:\n  distance_threshold: 0.01\n  distance_threshold: 0.02\n",
            "'distance_threshold'",
        ),
        ("crop: {z_max: 2, z_max: 3}\n", "'z_max'"),
        ("table: {}\ncrop: {}\ntable: {}\n", "'table'"),
    ],
)
def test_a_key_given_twice_is_refused_naming_it(tmp_path, text, key):
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    refused(path, (), f"{path}: not valid YAML (found key {key} twice at line")


def test_merge_keys_may_be_overridden(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_text(
        "table: {<<: {distance_threshold: 0.02, iterations: 50}, distance_threshold: 0.03}\n"
    )
    cfg = resolve(path)
    assert (cfg["table"].distance_threshold, cfg["table"].iterations) == (0.03, 50)


@pytest.mark.parametrize(
    "text, value",
    [
        ("5e-3", 0.005),
        ("1E3", 1000.0),
        ("1e+2", 100.0),
        (".5", 0.5),
        ("2.", 2.0),
        ("1_000", 1000.0),
        ("+1", 1.0),
        ("3", 3.0),
        ("0.25", 0.25),
        ("1.5e-2", 0.015),
    ],
)
def test_every_number_a_user_writes_is_a_number(text, value):
    assert parse_override(f"table.distance_threshold={text}")[2] == value
    assert resolve(None, [f"table.distance_threshold={text}"])["table"].distance_threshold == value


def test_negative_and_exponent_numbers_in_a_file(tmp_path):
    path = tmp_path / "n.yaml"
    path.write_text("crop: {z_min: -2, z_max: 1E1}\ntable: {distance_threshold: 5e-3}\n")
    cfg = resolve(path)
    assert (cfg["crop"].z_min, cfg["crop"].z_max) == (-2.0, 10.0)
    assert cfg["table"].distance_threshold == 0.005


@pytest.mark.parametrize("text", [".inf", "-.inf", ".nan", ".NaN", "1e400", "-1e999"])
def test_non_finite_numbers_are_refused_naming_the_option(tmp_path, text):
    refused(None, [f"crop.z_max={text}"], "stage 'crop'", "'z_max' must be a float")
    path = tmp_path / "inf.yaml"
    path.write_text(f"table:\n  distance_threshold: {text}\n")
    refused(path, (), f"{path}: stage 'table'", "'distance_threshold' must be a float")
    path.write_text(f"seed: {text}\n")
    refused(path, (), f"{path}: config", "'seed' must be an integer")


def test_huge_integers_are_refused(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("seed: " + "9" * 5000 + "\n")
    refused(path, (), f"{path}: not valid YAML", "4300 digits")
    path.write_text("table: {distance_threshold: " + "9" * 400 + "}\n")
    refused(path, (), "'distance_threshold' must be a float", "...")


def test_a_huge_unknown_key_is_quoted_short(tmp_path):
    path = tmp_path / "k.yaml"
    path.write_text("? " + "k" * 10_000 + "\n: 1\n")  # an explicit key: any length
    refused(path, (), f"{path}: unknown stage 'kkkk", "...")


def test_a_config_file_is_at_most_a_megabyte(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("# " + "x" * 2**20 + "\nseed: 1\n")
    refused(path, (), f"{path}: {path.stat().st_size} bytes; a config holds at most 1048576")
