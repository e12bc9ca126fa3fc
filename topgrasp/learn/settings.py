"""The settings of the learning experiment: one declaration each (`topgrasp.options.option`:
default, meaning, allowed values), which the library checks and the `topgrasp learn`
commands' flags take their defaults, help and choices from.

Light (no numpy): the command line reads it for --help.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from topgrasp.errors import ConfigError
from topgrasp.options import allowed, check_value, fields_of, option

# "ellipsoid-unit": the 26 ellipsoid normals scaled to unit length, directions only: the
# paper's lengths scale as 1 / eigenvalue (metres^-2), which swamps the regressions.
FEATURES = ("planar", "ellipsoid", "ellipsoid-unit")
MODELS = ("lr", "lwr")
# The paper's two, and "geometry": Gaussian over descriptors of the local geometry.
WEIGHTS = ("gaussian", "boundary", "geometry")
# How the principal components get their signs (topgrasp.learn.experiment's docstring).
ORIENTATIONS = ("none", "oracle", "label-free", "sign-free")
TAU = 0.8  # m, the paper's Gaussian bandwidth
# The paper does not give its k for the "special" weights: 30 per metre makes a training point
# 10 cm across the boundary weigh 1 / (1 + e^3) = 0.05 (0.95 on the query's side).
BOUNDARY_K = 30.0
NEIGHBOURS = 30  # k: the paper does not give its value


@dataclass(frozen=True)
class LearnSettings:
    """One setting of the experiment: the features, the model and its weights, how the
    components are oriented, and the cross-validation's folds and seed. Checked when made
    (`check`): a bad value is a ConfigError naming the setting."""

    features: str = option(
        "planar",
        "'planar', 'ellipsoid' (the paper's 26 normals) or "
        "'ellipsoid-unit' (the same, scaled to unit length).",
        choices=FEATURES,
    )
    model: str = option("lr", "'lr' or 'lwr'.", choices=MODELS)
    weights: str = option(
        "gaussian",
        "LWR weights: 'gaussian', 'boundary' (the paper's "
        "special weights) or 'geometry' (similar local geometry).",
        choices=WEIGHTS,
    )
    orientation: str = option(
        "none",
        "'none', 'oracle' (the paper's modified PCA: reads the "
        "test labels, so it cannot be trained for new grasps), "
        "'label-free' or 'sign-free' (regresses y y^T; planar only).",
        choices=ORIENTATIONS,
    )
    folds: int = option(20, "Cross-validation folds.", low=2)
    neighbours: int = option(NEIGHBOURS, "Neighbours of a grasp point.", low=3)
    tau: float = option(TAU, "Gaussian weights' bandwidth, metres.", low=0, low_open=True)
    boundary_k: float = option(
        BOUNDARY_K,
        "Special weights' steepness about the 0.35 m reach boundary, 1/m.",
        low=0,
        low_open=True,
    )
    seed: int = option(0, "Seed of the fold split.")

    def __post_init__(self):
        check(asdict(self))


def _not_allowed(name: str, value: Any, must: str) -> ConfigError:
    return ConfigError(naming=lambda n: f"{n(name)} {value}: must be {must}")


def check(values: Mapping[str, Any], training: bool = False) -> None:
    """ConfigError for the first setting in `values` (name -> value, any of LearnSettings')
    that is not allowed, alone or with the others; with `training`, also for a setting that
    cannot be trained for new grasps (the oracle). Its message is made from `naming`
    (topgrasp.errors), so that the CLI can call each setting by its flag."""
    for name, _, base, optional, constraint in fields_of(LearnSettings):
        if name in values:
            value = values[name]
            try:
                check_value("learn", name, value, base, optional, constraint)
            except ConfigError:
                must = allowed(base, optional, constraint)
                raise _not_allowed(name, value, must) from None
    features = values.get("features", "planar")
    orientation = values.get("orientation", "none")
    if orientation == "sign-free" and features != "planar":
        raise ConfigError(
            naming=lambda n: (
                f"{n('orientation')} sign-free works on planar features, not {features!r}"
            )
        )
    if training and orientation == "oracle":
        raise ConfigError(
            naming=lambda n: (
                f"{n('orientation')} oracle: it reads the label of "
                f"every grasp it orients, which a new grasp does "
                f"not have; use sign-free, label-free or none"
            )
        )


# `learn train`'s defaults: the label-free setting with the smallest cross-validated error in
# `experiment.table` (sign-free LWR with local-geometry weights; see `experiment.train`).
TRAINING = LearnSettings(model="lwr", weights="geometry", orientation="sign-free")
