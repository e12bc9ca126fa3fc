"""report.json follows its shipped JSON Schema, which rejects broken reports."""

import copy
import json

import jsonschema
import pytest

from topgrasp.io.results import schema


@pytest.fixture(scope="module")
def validator():
    eval_schema = schema("eval_report")
    jsonschema.Draft202012Validator.check_schema(eval_schema)
    return jsonschema.Draft202012Validator(eval_schema)


def test_the_mixed_report_follows_the_schema(validator, mixed_report, unscored_report):
    validator.validate(json.loads(json.dumps(mixed_report)))  # as report.json holds it
    validator.validate(unscored_report)


def _first(report, kind):
    return next(row for row in report["scans"] if kind in row)


@pytest.mark.parametrize(
    "break_it, where",
    [
        (lambda r: _first(r, "scores")["scores"].update(f_measure=1.5), "f_measure"),
        (lambda r: _first(r, "scores")["scores"].pop("grasp_validity"), "scans"),
        (lambda r: _first(r, "status").pop("status"), "scans"),  # neither status nor error
        (lambda r: _first(r, "status").update(error="both"), "scans"),
        (lambda r: _first(r, "error").pop("error"), "failures"),
        (lambda r: _first(r, "stages")["stages"].update(load=-1.0), "scans"),
        (lambda r: r["summary"].update(grasp_coverage=1.2), "summary"),
        (lambda r: r["summary"]["per_category"]["world"].pop("n_scenes"), "summary"),
        (lambda r: r.pop("config"), "config"),
        (lambda r: r.update(schema="topgrasp.grasps"), "schema"),
    ],
    ids=[
        "f_measure 1.5",
        "a score missing",
        "no status nor error",
        "status and error",
        "a failure without error",
        "negative time",
        "mean above 1",
        "category without count",
        "no config",
        "another schema",
    ],
)
def test_a_broken_report_fails_validation(validator, mixed_report, break_it, where):
    doc = copy.deepcopy(mixed_report)
    break_it(doc)
    errors = list(validator.iter_errors(doc))
    assert errors
    assert any(where in e.json_path or where in e.message for e in errors), [
        (e.json_path, e.message[:80]) for e in errors
    ]
