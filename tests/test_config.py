"""Config: one option declaration drives YAML, --set, validation and `stages show`."""

from pathlib import Path

import pytest
import yaml

from topgrasp.config import describe, from_mapping, resolve, to_yaml
from topgrasp.errors import ConfigError
from topgrasp.registry import STAGES

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def test_defaults_build_for_every_stage():
    cfg = resolve()
    assert list(cfg.stages) == list(STAGES)
    assert cfg.seed == 0


def test_default_yaml_is_exactly_the_builtin_defaults():
    # configs/default.yaml documents the defaults; it must never drift from the code.
    assert yaml.safe_load((CONFIGS / "default.yaml").read_text()) == resolve().as_dict()


@pytest.mark.parametrize("name", ["default.yaml", "seed-pcl.yaml", "seed-alphashape.yaml"])
def test_shipped_configs_are_valid(name):
    resolve(CONFIGS / name)


def test_yaml_then_set_overrides(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("table: {distance_threshold: 0.02}\nhull: {backend: convex}\n")
    cfg = resolve(f, ["table.distance_threshold=0.005", "seed=7"])
    assert cfg["table"].distance_threshold == 0.005
    assert cfg["hull"].backend == "convex"
    assert cfg.seed == 7


def test_round_trip_through_show():
    cfg = resolve(None, ["crop.z_max=1.1"])
    assert from_mapping(yaml.safe_load(to_yaml(cfg))) == cfg


@pytest.mark.parametrize(
    "raw, words",
    [
        ({"tabel": {}}, ["unknown stage 'tabel'", "valid: seed, gripper, robot, sim, load"]),
        ({"table": {"dist": 1}}, ["stage 'table'", "unknown option 'dist'", "distance_threshold"]),
        (
            {"table": {"distance_threshold": -0.01}},
            ["stage 'table': 'distance_threshold' must be a float in (0, inf); got -0.01"],
        ),
        ({"table": {"iterations": 2.5}}, ["'iterations' must be an integer in [1, inf)"]),
        ({"hull": {"backend": "qhull"}}, ["'backend' must be one of 'alphashape'", "got 'qhull'"]),
        ({"downsample": {"enabled": "yes"}}, ["'enabled' must be a boolean"]),
        ({"crop": {"z_min": 2.0, "z_max": 1.0}}, ["stage 'crop'", "'z_min' must be below 'z_max'"]),
        # hull.alpha was pcl's radius before hull.radius: set for pcl it would change nothing
        ({"hull": {"backend": "pcl", "alpha": 0.05}}, ["stage 'hull'", "circumradius is 'radius'"]),
        ({"seed": -1}, ["'seed' must be an integer in [0, inf)"]),
        ({"table": [1, 2]}, ["stage 'table' must map option names to values"]),
    ],
)
def test_bad_values_name_stage_and_key(raw, words):
    with pytest.raises(ConfigError) as e:
        from_mapping(raw)
    for w in words:
        assert w in str(e.value)
    assert "\n" not in str(e.value)


def test_errors_name_the_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("cluster: {tolerance: 0}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: stage 'cluster': 'tolerance' must be"):
        resolve(f)
    f.write_text("a: [1\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML"):
        resolve(f)
    with pytest.raises(ConfigError, match="no such config file"):
        resolve(tmp_path / "missing.yaml")


@pytest.mark.parametrize("item", ["table", "table.distance_threshold", "=3"])
def test_bad_set_syntax(item):
    with pytest.raises(ConfigError, match="expected stage.option=value"):
        resolve(None, [item])


def test_describe_lists_every_option_with_meaning():
    rows = describe("table")
    names = [r[0] for r in rows]
    assert names == ["distance_threshold", "iterations", "min_fraction", "planes"]
    assert all(r[3] for r in rows)
    with pytest.raises(ConfigError, match="unknown stage 'nope'"):
        describe("nope")
