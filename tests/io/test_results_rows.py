"""The `rows` encoding is named for what it is, and its documented example holds."""

import json

import numpy as np

from topgrasp.io import results
from topgrasp.io.results import decode_rows, encode_rows, schema


def test_rows_are_one_dimensional_counts_not_cocos_rle():
    """COCO's RLE is 2-D, column-major, with a size: pycocotools cannot read these counts,
    so no description may call them COCO's (issue 11)."""
    for text in (results.__doc__, json.dumps(schema())):
        assert "uncompressed RLE" not in text and "encoded as COCO" not in text
        assert "row indices" in text and "[2, 3, 1, 1] = rows 2, 3, 4 and 6" in text
    assert decode_rows([2, 3, 1, 1], 7).tolist() == [2, 3, 4, 6]
    assert encode_rows(np.array([6, 2, 4, 3])) == [2, 3, 1, 1]
    assert encode_rows(np.array([0, 1])) == [0, 2]  # from row 0: the first count may be 0
