"""The record of finished tasks (acrc_jsb.studies.tasks.Record): torn and corrupt lines, resume."""
import json

from acrc_jsb.studies import tasks


def write(path, text):
    path.write_text(text, encoding="utf-8")


def test_a_torn_last_line_is_cut_off_before_anything_is_appended(tmp_path):
    p = tmp_path / "cells.jsonl"
    write(p, '{"key": "a", "v": 1}\n{"key": "b", "v"')           # killed in mid-write
    rec = tasks.Record(p)
    assert set(rec.done()) == {"a"}
    rec.append({"key": "b", "v": 2})
    lines = p.read_text().splitlines()
    assert [json.loads(x)["key"] for x in lines] == ["a", "b"]     # no fragment glued to the new record
    assert tasks.Record(p).done()["b"]["v"] == 2


def test_corrupt_lines_are_dropped_and_their_task_flown_again_exactly_once(tmp_path):
    p = tmp_path / "cells.jsonl"
    write(p, '{"key": "a", "v": 1}\nnot json at all\n[1, 2]\n{"no key": 1}\n{"key": "c", "v": 3}\n')
    rec = tasks.Record(p)
    assert set(rec.done()) == {"a", "c"} and rec.dropped == 3
    flown = []

    def fly(t):
        flown.append(t["key"])
        return {"key": t["key"], "v": 0}
    todo = [{"key": k} for k in ("a", "b", "c")]
    tasks.run(todo, fly, rec, workers=0, progress=False)
    assert flown == ["b"]
    tasks.run(todo, fly, tasks.Record(p), workers=0, progress=False)      # and a second resume flies nothing
    assert flown == ["b"]
    assert sorted(json.loads(x)["key"] for x in p.read_text().splitlines()) == ["a", "b", "c"]


def test_records_are_strict_json(tmp_path):
    p = tmp_path / "r.jsonl"
    tasks.Record(p).append({"key": "a", "x": float("nan"), "y": float("inf")})
    assert json.loads(p.read_text()) == {"key": "a", "x": None, "y": None}
    assert "NaN" not in p.read_text()


def test_the_progress_bar_is_silent_where_stderr_is_not_a_terminal(capsys):
    import io

    s = io.StringIO()
    bar = tasks.Progress(3, stream=s)
    bar.step()
    bar.close()
    assert s.getvalue() == ""
