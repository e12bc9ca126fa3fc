"""Property tests of every reader of a user's file (issue 10), on fuzz/targets.py's targets.

Random bytes, and valid files (fuzz/corpus) mutated, make a reader raise a TopgraspError
at most (InputError for files, ConfigError for configs), never anything else, never a
warning (pytest turns warnings into errors), and never allocate more than a small multiple
of the input's size plus a fixed allowance (tracemalloc sees numpy's allocations too).
"""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from fuzz.targets import EXPECTED, TARGETS
from topgrasp.config import from_mapping, resolve
from topgrasp.errors import ConfigError, InputError
from topgrasp.io.jsonfile import parse_json
from topgrasp.io.results import check_document
from topgrasp.registry import STAGES

CORPUS = Path(__file__).resolve().parents[2] / "fuzz" / "corpus"
SEEDS = {name: [p.read_bytes() for p in sorted((CORPUS / name).iterdir())] for name in TARGETS}


#: What a reader may allocate for an input of n bytes: 64 n + 16 MB (float64 points from
#: one-byte coordinates are 8 n; plyfile's rows with lists ~140 bytes each, a few thousand
#: here).
def allowance(n: int) -> int:
    return 64 * n + 16 * 2**20


# deadline=None: a reader's first call imports pypcd4 or jsonschema (no flaky deadlines)
FEW = settings(
    max_examples=120,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def bounded(target: str, data: bytes) -> None:
    """Run a target: it may refuse the input, but only as topgrasp does, within bounds."""
    tracemalloc.start()
    try:
        TARGETS[target](data)
    except EXPECTED as e:
        assert "\n" not in str(e), str(e)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak <= allowance(len(data)), (peak, len(data))


@st.composite
def mutated(draw, target: str) -> bytes:
    """A seed of `target` with a few bytes flipped, inserted, deleted or a span repeated,
    or cut short: mostly still a plausible header, often promising what is not there."""
    data = bytearray(draw(st.sampled_from(SEEDS[target])))
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        what = draw(st.sampled_from(["flip", "insert", "delete", "digits", "repeat", "cut"]))
        if what == "flip":
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif what == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif what == "delete":
            del data[i : i + draw(st.integers(1, 16))]
        elif what == "digits":  # a count or size in a header becomes another number
            data[i:i] = str(draw(st.sampled_from([0, -1, 10**9, 2**31, 2**64, 10**30]))).encode()
        elif what == "repeat":
            data[i:i] = data[i : i + draw(st.integers(1, 64))] * draw(st.integers(2, 50))
        else:
            del data[i:]
    return bytes(data)


@pytest.mark.parametrize("target", ["ply", "pcd", "stage"])
@FEW
@given(data=st.data())
def test_cloud_readers_on_random_and_mutated_files(target, data):
    if data.draw(st.booleans()):
        prefix = {"ply": b"ply\n", "pcd": b"VERSION 0.7\n", "stage": b"ply\n"}[target]
        raw = data.draw(st.sampled_from([b"", prefix])) + data.draw(st.binary(max_size=512))
    else:
        raw = data.draw(mutated(target))
    bounded(target, raw)


@FEW
@given(raw=st.one_of(st.binary(max_size=512), mutated("grasps")))
def test_grasps_reader_on_random_and_mutated_files(raw):
    bounded("grasps", raw)


# ----------------------------------------------------------------------------- JSON values

JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=10),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=30,
)


def edit(doc, path: list, value):
    """`doc` with the value at `path` (keys or indices; as far as it goes) replaced."""
    doc = json.loads(json.dumps(doc))
    node = doc
    for step in path[:-1]:
        if isinstance(node, dict) and node:
            node = node[sorted(node)[step % len(node)]]
        elif isinstance(node, list) and node:
            node = node[step % len(node)]
    if isinstance(node, dict) and node:
        node[sorted(node)[path[-1] % len(node)]] = value
    elif isinstance(node, list) and node:
        node[path[-1] % len(node)] = value
    return doc


@FEW
@given(
    path=st.lists(st.integers(0, 50), min_size=1, max_size=7),
    value=JSON,
    seed=st.sampled_from(SEEDS["grasps"]),
)
def test_a_grasps_document_with_any_value_anywhere(path, value, seed):
    bounded("grasps", json.dumps(edit(json.loads(seed), path, value)).encode())


@FEW
@given(value=JSON)
def test_check_document_refuses_any_value_as_input_error(value):
    try:
        check_document(value, "doc.json")
    except InputError as e:
        assert str(e).startswith("doc.json: ")


@FEW
@given(text=st.text(max_size=200) | JSON.map(json.dumps))
def test_parse_json_raises_only_input_errors(text):
    try:
        parse_json(text, "x.json")
    except InputError as e:
        assert str(e).startswith("x.json: ")


# ----------------------------------------------------------------------------- config

NAMES = sorted(STAGES) + ["seed", "gripper", "nope"]
OPTIONS = sorted(
    {name for info in STAGES.values() for name in info.Config.__dataclass_fields__}
) + ["max_opening", "nope"]
SCALAR = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats()
    | st.text(max_size=8)
    | st.sampled_from(["pcl", "antipodal", "5e-3", ".inf"])
)
VALUE = st.recursive(
    SCALAR,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.sampled_from(OPTIONS), inner, max_size=3)
    ),
    max_leaves=12,
)


@FEW
@given(
    raw=st.dictionaries(
        st.sampled_from(NAMES) | st.text(max_size=5),
        st.dictionaries(st.sampled_from(OPTIONS) | st.text(max_size=5), VALUE, max_size=4) | VALUE,
        max_size=4,
    )
)
def test_any_mapping_is_a_config_or_a_config_error(raw):
    try:
        from_mapping(raw, "c.yaml")
    except ConfigError as e:
        assert str(e).startswith("c.yaml: ") and len(str(e)) < 1000, str(e)


@FEW
@given(
    items=st.lists(
        st.builds(
            "{}.{}={}".format,
            st.sampled_from(NAMES),
            st.sampled_from(OPTIONS),
            st.text(max_size=30) | VALUE.map(json.dumps),
        )
        | st.text(max_size=30),
        max_size=3,
    )
)
def test_any_override_is_a_config_or_a_config_error(items):
    try:
        resolve(None, items)
    except ConfigError as e:
        assert "\n" not in str(e) and len(str(e)) < 1000, str(e)


@FEW
@given(
    raw=st.one_of(st.binary(max_size=300), mutated("config"), st.text(max_size=300).map(str.encode))
)
def test_config_files_random_and_mutated(raw):
    bounded("config", raw)
