"""Every JSON reader goes through io/jsonfile.py: bounded size and depth, no NaN or inf in a
user's document, no 5000-digit integers, and `rows` that cannot decode to more rows than
the file has (issue 10). Each is one line on stderr naming the file, never a traceback."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import pytest

from tests.test_cli import assert_fails, cli
from topgrasp.errors import InputError
from topgrasp.io import jsonfile
from topgrasp.io.jsonfile import parse_json, read_json
from topgrasp.io.limits import MAX_DEPTH, deeper_than, quote
from topgrasp.io.results import decode_rows, rows_count

SAMPLES = Path(__file__).resolve().parents[2] / "data" / "samples"
SEED_WORLD = SAMPLES / "seed_world.ply"
DEEP = "[" * 100_000 + "]" * 100_000


# ----------------------------------------------------------------------------- the helper


@pytest.mark.parametrize(
    "text, words",
    [
        (DEEP, [f"JSON nested more than {MAX_DEPTH} deep"]),  # a RecursionError in json
        ('{"a": ' * 101 + "1" + "}" * 101, [f"nested more than {MAX_DEPTH} deep"]),  # parses
        ("[" + "9" * 5000 + "]", ["not valid JSON", "4300 digits"]),
        ('{"x": NaN}', ["not valid JSON: NaN is not a number JSON allows"]),
        ("[-Infinity]", ["not valid JSON: -Infinity"]),
        ("[1e999]", ["not valid JSON: 1e999 is too large for a number"]),
        ("[1, 2", ["not valid JSON", "line 1 column 6"]),
        (b"\xff[]", ["not UTF-8 text"]),
    ],
)
def test_parse_json_refuses_with_one_line_naming_the_source(text, words):
    with pytest.raises(InputError) as e:
        parse_json(text, "doc.json")
    message = str(e.value)
    assert message.startswith("doc.json: ") and "\n" not in message, message
    for w in words:
        assert w in message, message


def test_parse_json_reads_ordinary_documents_and_strings_full_of_brackets():
    text = json.dumps({"a": ["[[[[" * 200, {"b": [1.5, -2, None, True]}], "c": '\\"]]'})
    assert parse_json(text, "x") == json.loads(text)
    assert parse_json('{"x": NaN}', "x", allow_nan=True)["x"] != 0  # nan
    assert not deeper_than(json.loads('["[", {"a": ["\\"["]}]'), 3)
    assert deeper_than(json.loads('["[", {"a": ["\\"["]}]'), 2)
    assert parse_json('{"a": ' * 100 + "1" + "}" * 100, "x") is not None  # 100 levels: read


def test_an_unterminated_string_of_escaped_quotes_is_refused_in_linear_time():
    # the first depth scan (a regex) retried from every quote: 20 KB of these took 25 s
    start = time.perf_counter()
    with pytest.raises(InputError, match="not valid JSON: Unterminated string"):
        parse_json('["' + '\\"' * 2_000_000, "x.json")
    assert time.perf_counter() - start < 5


def test_read_json_bounds_the_file_size(tmp_path, monkeypatch):
    path = tmp_path / "big.json"
    path.write_text("[" + "0," * 600 + "0]")
    assert len(read_json(path)) == 601
    monkeypatch.setattr(jsonfile, "MAX_TEXT_BYTES", 1000)
    with pytest.raises(
        InputError,
        match=r"big.json: 1203 bytes; topgrasp reads JSON files "
        r"of at most 1000 bytes",
    ):
        read_json(path)
    with pytest.raises(InputError, match="nothing.json: no such file"):
        read_json(tmp_path / "nothing.json")


def test_quote_never_builds_a_huge_repr():
    # a billion laughs: 9**9 items by reference, repr would take minutes and gigabytes
    value = ["lol"] * 9
    for _ in range(8):
        value = [value] * 9
    start = time.perf_counter()
    text = quote(value)
    assert time.perf_counter() - start < 0.1
    assert len(text) <= 60 and text.startswith("[[[[[[[[['lol', 'lol'")
    assert quote("x" * 10**6).endswith("...") and quote(1.5) == "1.5"


# ----------------------------------------------------------------------------- rows


def test_rows_are_checked_before_they_are_decoded():
    assert rows_count([2, 3, 1, 1], 7) == 4
    assert decode_rows([2, 3, 1, 1], 7).tolist() == [2, 3, 4, 6]
    assert decode_rows([], 0).tolist() == []
    for counts, words in [
        ([0, 300_000_000], "past the 100 rows"),
        ([1, 2, 3], "even number"),
        ([5, -1], ">= 0"),
        ([1.5, 2], ">= 0"),
        ([2**63, 2**63], "past the 100 rows"),
        ([True, 1], ">= 0"),
    ]:
        with pytest.raises(ValueError, match=words):
            decode_rows(counts, 100)


# ----------------------------------------------------------------------------- the commands


@pytest.fixture(scope="module")
def detected(tmp_path_factory):
    folder = tmp_path_factory.mktemp("json")
    shutil.copy(SEED_WORLD, folder / "seed_world.ply")
    result = cli("detect", folder / "seed_world.ply", "-o", folder / "seed_world.json", "-q")
    assert result.exit_code == 0, result.stderr
    return folder, json.loads((folder / "seed_world.json").read_text())


def write_doc(folder: Path, doc) -> Path:
    path = folder / "edited.json"
    path.write_text(json.dumps(doc))
    return path


def test_view_refuses_rows_past_the_cloud_without_allocating_them(detected):
    folder, doc = detected
    doc = json.loads(json.dumps(doc))
    doc["objects"][0]["rows"] = [0, 300_000_000]  # decoded: 2.4 GB of row numbers
    start = time.perf_counter()
    assert_fails(
        cli("view", write_doc(folder, doc), "-o", folder / "v.png"),
        1,
        "seed_world.ply",
        "rows run to row 299999999, past the 307200 rows",
    )
    assert time.perf_counter() - start < 20
    assert not (folder / "v.png").exists()


def test_view_refuses_a_document_repeating_its_objects(detected):
    folder, doc = detected
    doc = json.loads(json.dumps(doc))
    # each copy costs a decode of its rows; the copies hold more points than the cloud keeps
    doc["objects"] = doc["objects"][:1] * (doc["n_points"] // doc["objects"][0]["n_points"] + 2)
    assert_fails(
        cli("view", write_doc(folder, doc), "-o", folder / "v.png"),
        1,
        "objects hold",
        "more than the",
        "its config keeps",
    )


@pytest.mark.parametrize("command", ["view", "compare", "train", "model", "stage"])
def test_deep_json_is_one_line_naming_the_file(detected, tmp_path, command, request):
    folder, doc = detected
    deep = tmp_path / "deep.json"
    deep.write_text(DEEP)
    if command == "view":
        args = ["view", deep, "-o", tmp_path / "v.png"]
    elif command == "compare":
        args = ["eval", "--compare", deep, deep]
    elif command == "train":
        (tmp_path / "set").mkdir()
        shutil.copy(deep, tmp_path / "set" / "labels.json")
        deep = tmp_path / "set" / "labels.json"
        args = ["learn", "train", tmp_path / "set", "-o", tmp_path / "m.json"]
    elif command == "model":
        args = [
            "detect",
            folder / "seed_world.ply",
            "-o",
            tmp_path / "g.json",
            "--orientation-model",
            deep,
        ]
    else:
        deep = stage_file(request.getfixturevalue("table_stage"), tmp_path, lambda t: DEEP)
        args = ["stage", "cluster", deep, "-o", tmp_path / "next.ply"]
    # an orientation model that does not load is a usage error: refused before any scene
    assert_fails(
        cli(*args), 2 if command == "model" else 1, str(deep), "JSON nested more than 100 deep"
    )


@pytest.fixture(scope="module")
def table_stage(detected):
    """The stage file `stage table` writes of the sample, run stage by stage to it."""
    folder, _ = detected
    path = folder / "seed_world.ply"
    for name in ("load", "crop", "denoise", "downsample", "table"):
        result = cli("stage", name, path, "-o", folder / f"{name}.ply")
        assert result.exit_code == 0, result.stderr
        path = folder / f"{name}.ply"
    return path


def stage_file(table_stage: Path, tmp_path: Path, edit) -> Path:
    """A copy of the table stage file, its header's document replaced by edit(its text)."""
    head, body = table_stage.read_bytes().split(b"end_header\n", 1)
    marker = b"comment topgrasp-scene "
    before, rest = head.split(marker, 1)
    text, after = rest.split(b"\n", 1) if b"\n" in rest else (rest, b"")
    path = tmp_path / "table.ply"
    path.write_bytes(
        before + marker + edit(text.decode()).encode() + b"\n" + after + b"end_header\n" + body
    )
    return path


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda t: t.replace('"normal":[', '"normal":[NaN,', 1), ["NaN is not a number"]),
        (lambda t: t.replace('"normal":[', '"normal":[1e999,', 1), ["1e999 is too large"]),
        (
            lambda t: json.dumps({**json.loads(t), "n_points": "lots"}),
            ["not a valid topgrasp.grasps document", "n_points: 'lots' is not of type 'integer'"],
        ),
        (lambda t: "[" + "1" * 5000 + "]", ["4300 digits"]),
    ],
)
def test_edited_stage_file_headers_are_refused_naming_the_file(table_stage, tmp_path, edit, words):
    path = stage_file(table_stage, tmp_path, edit)
    assert_fails(
        cli("stage", "cluster", path, "-o", tmp_path / "next.ply"),
        1,
        f"{path}: its header's document",
        *words,
    )


def test_stage_file_excluded_rows_cannot_outgrow_the_cloud(table_stage, tmp_path):
    path = stage_file(
        table_stage,
        tmp_path,
        lambda t: t.replace(
            '"excluded":[]', '"excluded":[{"n_points":1,"reason":"x","rows":[0,300000000]}]'
        ),
    )
    assert_fails(
        cli("stage", "cluster", path, "-o", tmp_path / "next.ply"), 1, str(path), "past the"
    )


def test_learn_train_refuses_huge_labels_without_a_warning(tmp_path, capfd):
    folder = tmp_path / "set"
    shutil.copytree(SAMPLES / "grasp_labels", folder)
    doc = json.loads((folder / "labels.json").read_text())
    doc["scenes"][0]["grasps"][0]["label"] = [1e308, 1e308, 0.0]  # finite; its norm is not
    (folder / "labels.json").write_text(json.dumps(doc))
    assert_fails(
        cli("learn", "train", folder, "-o", tmp_path / "m.json"),
        1,
        "labels.json: scenes[0].grasps[0].label: must be a finite non-zero 3-vector",
        "within +-1e+06",
    )
    assert "RuntimeWarning" not in capfd.readouterr().err
