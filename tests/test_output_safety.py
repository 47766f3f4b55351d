"""Nothing flown or written is lost: claiming an output folder, writer faults, signals at any moment."""
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from acrc_jsb import cli as cli_module
from acrc_jsb import interrupts
from acrc_jsb.errors import OutputError, RuntimeFault, Terminated
from acrc_jsb.outputs import results
from acrc_jsb.studies import runner, scenario


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "acrc_jsb.cli", *args], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


def dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def leftovers(folder, name):
    """Temporary folders and locks a run of ``name`` may leave beside it."""
    return sorted(p.name for p in Path(folder).glob(f".{name}.*"))


@pytest.fixture(scope="module")
def short_run():
    sc = scenario.load("case1", controllers=["baseline"])
    sc = scenario.with_duration(sc, 2.0)
    return sc, [runner.fly(sc, "baseline")]


def test_of_two_runs_into_one_folder_exactly_one_wins(tmp_path):
    first = results.Destination(tmp_path / "out")
    with pytest.raises(OutputError, match=r"another acrc-jsb process \(\d+\) is writing this folder"):
        results.Destination(tmp_path / "out")
    first.abandon()
    assert leftovers(tmp_path, "out") == [] and not (tmp_path / "out").exists()
    results.Destination(tmp_path / "out").abandon()       # free again once released


def test_what_a_run_that_died_left_is_taken_over_and_removed(tmp_path):
    pid = dead_pid()
    (tmp_path / ".out.lock").write_text(f"{pid}\n")
    stale = tmp_path / f".out.acrc-tmp-{pid}-x1y2z3"
    stale.mkdir()
    (stale / "timeseries_baseline.csv").write_text("half")
    mine = tmp_path / f".out.acrc-tmp-{os.getpid()}-alive"     # a live process's folder is left alone
    mine.mkdir()
    backup = tmp_path / ".out.2024"                               # a user's folder, named like a pid
    backup.mkdir()
    (backup / "keep.txt").write_text("mine")
    dest = results.Destination(tmp_path / "out")
    assert dest.cleaned == [stale] and not stale.exists() and mine.exists()
    assert (backup / "keep.txt").read_text() == "mine"
    dest.abandon()


def test_a_folder_that_appears_in_the_way_during_the_flight_costs_nothing(tmp_path, short_run):
    sc, runs = short_run
    dest = results.Destination(tmp_path / "run")
    (tmp_path / "run").mkdir()                                # someone else's, while the run flew
    (tmp_path / "run" / "mine.txt").write_text("theirs")
    with pytest.raises(RuntimeFault, match=r"appeared while the run flew .* what was flown is in .*run\.kept-"):
        results.write_run(dest, sc, runs, plots=False)
    assert (tmp_path / "run" / "mine.txt").read_text() == "theirs"
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("run.kept-")]
    assert len(kept) == 1 and (kept[0] / "timeseries_baseline.csv").is_file()
    assert leftovers(tmp_path, "run") == []


def test_claiming_a_deep_folder_that_then_fails_leaves_no_folders(tmp_path):
    dest = results.Destination(tmp_path / "a" / "b" / "run")
    dest.abandon()
    assert list(tmp_path.iterdir()) == []


def test_force_on_a_link_is_refused_and_keeps_both(tmp_path, short_run):
    sc, runs = short_run
    real = tmp_path / "real"
    results.write_run(real, sc, runs, plots=False)
    (tmp_path / "link").symlink_to(real)
    with pytest.raises(OutputError, match="is a symbolic link; give the folder it names"):
        results.write_run(tmp_path / "link", sc, runs, plots=False, force=True)
    assert (real / "metrics.json").is_file() and (tmp_path / "link").is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]


def test_a_killed_run_is_cleaned_up_by_the_next(tmp_path):
    out = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", "run", "--scenario", "case2", "--out", str(out)],
                         stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not leftovers(tmp_path, "killed") and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    p.kill()
    p.wait()
    assert leftovers(tmp_path, "killed"), "the run was killed before it claimed its folder"
    again = cli("run", "--scenario", "case1", "--controllers", "baseline", "--duration-s", "2", "--no-plots",
                "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "left by a run that died" in again.stderr
    assert leftovers(tmp_path, "killed") == [] and (out / "metrics.json").is_file()


def test_force_replaces_only_a_folder_this_tool_wrote(tmp_path, short_run):
    sc, runs = short_run
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="was not written by acrc-jsb"):
        results.Destination(theirs, force=True)
    assert (theirs / "thesis.tex").read_text() == "years of work"
    (tmp_path / "empty").mkdir()                              # an empty folder holds nothing to lose
    results.write_run(tmp_path / "empty", sc, runs, plots=False)
    ours = tmp_path / "ours"
    results.write_run(ours, sc, runs, plots=False)
    assert results.written_by_us(ours)
    results.write_run(ours, sc, runs, plots=False, force=True)
    assert (ours / "metrics.json").is_file() and leftovers(tmp_path, "ours") == []


@pytest.mark.parametrize("where,code", [("to_csv", errno.ENOSPC), ("rename", errno.EEXIST),
                                        ("write_text", errno.EROFS)])
def test_a_write_that_fails_leaves_nothing_half_written(tmp_path, short_run, monkeypatch, where, code):
    sc, runs = short_run
    out = tmp_path / "run"
    dest = results.Destination(out)

    def fail(*a, **k):
        raise OSError(code, os.strerror(code))
    if where == "to_csv":
        monkeypatch.setattr(pd.DataFrame, "to_csv", fail)
    elif where == "rename":
        monkeypatch.setattr(Path, "rename", fail)
    else:
        monkeypatch.setattr(Path, "write_text", fail)
    with pytest.raises(RuntimeFault, match=os.strerror(code)) as caught:
        results.write_run(dest, sc, runs, plots=False)
    assert "\n" not in str(caught.value)
    assert not out.exists() and not out.with_name("run.partial").exists()
    assert leftovers(tmp_path, "run") == []


def test_a_write_fault_is_exit_status_3_in_one_line(tmp_path, monkeypatch, capsys):
    def full(*a, **k):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(pd.DataFrame, "to_csv", full)
    status = cli_module.main(["run", "--scenario", "case1", "--controllers", "baseline", "--duration-s", "1",
                              "--no-plots", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 3
    assert err[-1].startswith("acrc-jsb: error: ") and "No space left on device" in err[-1]
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("out", [".", "..", "/"])
def test_an_output_folder_that_is_not_a_folder_of_its_own_is_refused(out, tmp_path):
    p = cli("run", "--scenario", "case1", "--out", out, cwd=tmp_path)
    assert p.returncode == 2 and "give a folder of its own" in p.stderr and "Traceback" not in p.stderr


def test_an_unwritable_place_is_found_before_anything_flies(tmp_path):
    (tmp_path / "file").write_text("x")
    for out in ("/proc/acrc-jsb-run", str(tmp_path / "file" / "run")):
        p = cli("run", "--scenario", "case2", "--out", out)
        assert p.returncode == 2, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and "(nothing was run)" in p.stderr
        assert "Traceback" not in p.stderr


@pytest.mark.parametrize("mask,mode", [(0o022, 0o755), (0o077, 0o700)])
def test_folders_follow_the_umask(tmp_path, short_run, mask, mode):
    sc, runs = short_run
    old = os.umask(mask)
    try:
        doc = results.write_run(tmp_path / "run", sc, runs, plots=False)
    finally:
        os.umask(old)
    assert os.stat(doc["written_to"]).st_mode & 0o777 == mode


def test_metrics_json_is_strict(tmp_path, short_run):
    sc, runs = short_run
    r = runner.not_flown("acrc", "failed on purpose")
    doc = results.write_run(tmp_path / "run", sc, [*runs, r], plots=False)
    text = (Path(doc["written_to"]) / "metrics.json").read_text()

    def refuse(token):
        raise ValueError(f"bare {token} in metrics.json")
    json.loads(text, parse_constant=refuse)


def test_a_signal_while_writing_waits_for_the_folder_to_be_complete(tmp_path, short_run, monkeypatch):
    sc, runs = short_run
    real = pd.DataFrame.to_csv

    def signalled_mid_write(self, *a, **k):
        os.kill(os.getpid(), signal.SIGTERM)              # delivered now, honoured after the folder is in place
        return real(self, *a, **k)
    monkeypatch.setattr(pd.DataFrame, "to_csv", signalled_mid_write)
    old = interrupts.install()
    try:
        with pytest.raises(Terminated) as caught:
            results.write_run(tmp_path / "run", sc, runs, plots=False, partial=True)
    finally:
        interrupts.restore(old)
    assert caught.value.written["written_to"].endswith("run.partial")
    assert (tmp_path / "run.partial" / "timeseries_baseline.csv").is_file()
    assert leftovers(tmp_path, "run") == []


def _check_after_signal(out, p, sig, total_rows):
    """What a run signalled with ``sig`` must leave: a finished run, nothing (not yet flying), or
    DIR.partial with what was flown; never a traceback or a temporary folder."""
    rc, err = p.returncode, p.stderr
    assert "Traceback" not in err, err
    assert leftovers(out.parent, out.name) == [], err
    assert rc in (0, 143 if sig == signal.SIGTERM else 130), (rc, err)
    partial = out.with_name(out.name + ".partial")
    if out.exists():                     # finished, or the signal came once the folder was in place
        assert json.loads((out / "metrics.json").read_text())["complete"] is True and not partial.exists()
        return "finished" if rc == 0 else "after writing"
    if not partial.exists():
        assert "removed" not in err
        return "before flying"
    doc = json.loads((partial / "metrics.json").read_text())
    assert doc["complete"] is False
    for name, c in doc["controllers"].items():
        f = partial / f"timeseries_{name}.csv"
        rows = len(pd.read_csv(f)) if f.exists() else 0
        if c["status"] == "ok":
            assert rows == total_rows, (name, rows)
        else:
            assert c["status"] == "interrupted" and rows <= total_rows
    return "partial"


def _wait_for_handler(p, timeout_s=60.0):
    """Wait until process ``p`` catches SIGTERM (Linux: its /proc status; elsewhere, no wait)."""
    status = Path(f"/proc/{p.pid}/status")
    end = time.monotonic() + timeout_s
    while status.exists() and time.monotonic() < end and p.poll() is None:
        caught = [ln for ln in status.read_text().splitlines() if ln.startswith("SigCgt:")]
        if caught and int(caught[0].split()[1], 16) >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.005)


def _signal_when(args, out, after, delay_s, sig):
    """Start a run, wait for a line of its progress starting with ``after`` (None: its start), wait
    ``delay_s`` more, send ``sig``; return the finished process with its stderr."""
    import threading

    start = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "acrc_jsb.cli", *args, "--out", str(out)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen, lines = threading.Event(), []

    def read():
        for line in p.stderr:
            lines.append(line)
            if after is not None and line.strip().startswith(after):
                seen.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if after is not None:
        assert seen.wait(300), "".join(lines)
    else:                                 # from the moment the program handles signals (the interpreter's own
        _wait_for_handler(p)              # start-up, before any of its code runs, is not the program's)
    waited = time.monotonic() - start
    time.sleep(delay_s)
    sent = time.monotonic() - start
    p.send_signal(sig)
    p.wait(timeout=300)
    reader.join(timeout=60)
    p.stderr = "".join(lines)
    # when each thing happened, for a moment that gave what it should not
    p.timeline = f"waited {waited:.3f} s, signalled at {sent:.3f} s, ended at {time.monotonic() - start:.3f} s " \
                 f"with {p.returncode}: {p.stderr!r}"
    return p


# (the line the signal waits for, then how long): the start-up and trim, each flight, between two
# controllers, and the writing of the folder
MOMENTS = ((None, 0.3), (None, 0.8), ("baseline:", 0.0), ("baseline:", 0.1), ("acrc:", 0.05), ("acrc:", 0.2),
           ("nn:", 0.0), ("nn:", 0.3))


@pytest.mark.slow
def test_signals_at_many_moments_of_a_run_keep_what_was_flown(tmp_path):
    args = ["run", "--scenario", "case2", "--duration-s", "40", "--no-plots"]
    total_rows = 40 * 100 + 1                         # 100 Hz, both ends
    seen, timelines = [], []
    for k, (after, delay_s) in enumerate(MOMENTS):
        sig = signal.SIGINT if k % 2 == 0 else signal.SIGTERM
        out = tmp_path / f"r{k}"
        p = _signal_when(args, out, after, delay_s, sig)
        timelines.append(p.timeline)
        seen.append(_check_after_signal(out, p, sig, total_rows))
    print(list(zip(MOMENTS, seen)))
    # every outcome above kept what was flown; which outcome a moment gives depends on the machine's
    # speed, except these: before the trims nothing has flown, and right after the baseline's
    # flight the next one is flying
    assert seen[0] == "before flying" and seen[MOMENTS.index(("baseline:", 0.0))] == "partial", \
        (seen, timelines)
    # with figures: the writing is most of the run's life
    out = tmp_path / "plotted"
    p = _signal_when(["run", "--scenario", "case2", "--duration-s", "20"], out, "nn:", 0.5, signal.SIGTERM)
    assert _check_after_signal(out, p, signal.SIGTERM, 2001) == "after writing"
