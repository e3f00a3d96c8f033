"""The labels CSV of ``evaluate input=... labels=...``: columns by name (any order, case, a
byte-order mark), frames whole numbers from 0, anything else named by its line."""

from __future__ import annotations

import pytest

from pedstate.errors import InputError
from pedstate.tracks.labels import read_labels

EXPECTED = {("clip_a", "1", 5): 1, ("clip_a", "1", 6): 0}


def labels(tmp_path, text: str, encoding: str = "utf-8"):
    path = tmp_path / "labels.csv"
    path.write_bytes(text.encode(encoding))
    return path


@pytest.mark.parametrize("text,encoding", [
    ("clip,track,frame,action\nclip_a,1,5,walking\nclip_a,1,6,standing\n", "utf-8"),
    ("frame,action,track,clip\n5,walking,1,clip_a\n6,standing,1,clip_a\n", "utf-8"),  # by name, not position
    ("clip,track,frame,action\r\nclip_a,1,5,walking\r\nclip_a,1,6,standing\r\n", "utf-8-sig"),  # Excel's BOM
    ("\ufeffaction,frame,track,clip\nwalking,5,1,clip_a\nstanding,6.0,1,clip_a\n", "utf-8"),
    ("Clip, Track ,FRAME,Action\nclip_a,1,5,walking\nclip_a,1,6,standing\n", "utf-8"),
])
def test_columns_are_matched_by_name(tmp_path, text, encoding):
    assert read_labels(labels(tmp_path, text, encoding)) == EXPECTED


@pytest.mark.parametrize("text,problem", [
    ("clip,track,frame\nclip_a,1,5\n", "no column action"),
    ("clip,track,frame,action,Frame\nclip_a,1,5,walking,6\n", "column frame given twice"),
])
def test_a_header_without_the_columns_is_named(tmp_path, text, problem):
    with pytest.raises(InputError, match=problem) as err:
        read_labels(labels(tmp_path, text))
    assert err.value.entry == "header"


@pytest.mark.parametrize("frame", ["-5", "3.5", "inf", "1e30", "nan", "five"])
def test_a_frame_that_is_no_frame_number_is_a_bad_row(tmp_path, frame):
    path = labels(tmp_path, f"clip,track,frame,action\nclip_a,1,5,walking\nclip_a,1,{frame},standing\n")
    with pytest.raises(InputError, match="frame must be a whole number") as err:
        read_labels(path)
    assert err.value.entry == "line 3"
    skips = {}
    assert read_labels(path, strict=False, skips=skips) == {("clip_a", "1", 5): 1} and skips == {"bad_label": 1}
