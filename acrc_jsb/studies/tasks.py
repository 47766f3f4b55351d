"""Independent flights as Dask tasks, their results recorded one by one: shared by sweeps, the
evaluation suite, the margins and the tuning.

* :class:`Record`: an append-only JSON-lines file of finished tasks, each record flushed and
  synced before the next; read back on ``--resume``. A torn last line (a kill in mid-write) is cut
  off before anything is appended, and a line that is not a record of this kind is dropped (and
  reported), so its task is flown again exactly once.
* :func:`run`: every task not yet recorded, on local worker processes, an existing Dask cluster
  (``scheduler``, reached within ``scheduler_timeout`` seconds or a one-line error), or serially in
  this process (``workers = 0``); a progress bar on stderr where stderr is a terminal.

A task is a dict with a unique ``"key"``; ``fn(task)`` returns its record (a JSON-able dict with
that key), and must not raise for a flight that merely cannot be flown.
"""
from __future__ import annotations

import functools
import json
import math
import os
import sys
import time
from pathlib import Path

from ..errors import OutputError, RuntimeFault
from ..interrupts import take_swallowed


def _refuse(token):
    raise ValueError(token)


def _no_repeats(pairs):
    """A JSON object as a dict, refusing a key given twice (the writer never writes one: which of
    the two would count cannot be known)."""
    out = dict(pairs)
    if len(out) != len(pairs):
        raise ValueError("a key given twice")
    return out


def _parse(line):
    """A record line as a dict with a string key, or None. A text holding a lone surrogate
    (``"\\ud800"``, strict JSON, but no text the writer, which writes UTF-8, can write) is none."""
    try:
        rec = json.loads(line, parse_constant=_refuse, object_pairs_hook=_no_repeats)
        json.dumps(rec, ensure_ascii=False).encode("utf-8")
    except (ValueError, RecursionError):        # (UnicodeEncodeError is a ValueError)
        return None
    return rec if isinstance(rec, dict) and isinstance(rec.get("key"), str) else None


def _matches(rec, task):
    """The record is its task's: every plain value they both hold is the same (a null one too: a
    tuning's flight, whose ``check`` is null, edited into a margin check was kept)."""
    if task is None:
        return False
    if any(rec.get(result) is not None and not task.get(key) for result, key in RESULT_NEEDS.items()):
        return False
    return all(rec[k] == v and type(rec[k]) is type(v)     # as written: false is no seed 0, 0.0 no seed 0
               for k, v in task.items() if k in rec and isinstance(v, (str, int, float, bool, type(None))))


# a result a record holds only where its task has the key (an evaluation's second pass: only a
# scenario flown twice over has one; a value given to another was reported as found)
RESULT_NEEDS = {"second_pass_over_first_pass": "passes"}


# what a task records: a flight's (a sweep's cell, an evaluation's or a tuning's flight), a margin
# search's, a tuning's margin check's; each study takes back only the statuses it writes itself
FLIGHT_STATUSES = ("ok", "diverged", "failed", "untrimmable")
MARGIN_STATUSES = ("ok", "failed", "baseline_did_not_complete")
CHECK_STATUSES = ("ok", "unstable", "failed")


def finite_or_none(rec, keys, needed=(), statuses=FLIGHT_STATUSES, fields=None, required=()):
    """A study's check of its record: each of ``keys`` (metrics, all non-negative) absent, null or a
    finite number at least 0, and each of ``needed`` present where the status is "ok" (a flight
    flown whole has them all); the status one of ``statuses``, those this study writes; the
    reason, if any, a text (never null: the writer writes "" where it has nothing to say), and one that says something wherever the status is not "ok" (the
    writer always says why); given ``fields`` (every key the study's records hold), no other key;
    each of ``required`` (its task's own fields and :data:`RECORD_FIELDS`, which the writer always
    writes) present: a record without its altitude or its controller matched its task by key alone.
    A flight's record agrees with itself: "ok" with no reason (a flight flown whole has none), and
    "untrimmable" with no metric (nothing was flown); a failed or diverged one may hold the metrics
    of the part flown."""
    status, reason = rec.get("status", "ok"), rec.get("reason")
    flight = tuple(statuses) == FLIGHT_STATUSES
    return (status != "ok" or all(rec.get(k) is not None for k in needed)) \
        and all(rec.get(k) is None or _metric(rec[k], k) for k in keys) \
        and status in statuses and ("reason" not in rec or isinstance(reason, str)) \
        and len(reason or "") <= REASON_MAX_CHARS and (status == "ok" or bool((reason or "").strip())) \
        and not (flight and status == "ok" and reason) \
        and not (flight and status == "untrimmable" and any(rec.get(k) is not None for k in keys if k != "wall_s")) \
        and (fields is None or set(rec) <= set(fields)) and all(k in rec for k in required) \
        and all(_at_most(rec.get(a), rec.get(b)) for a, b in BOUNDED_BY)


# (a, b): a metric that is never above another of the same signal (an RMS above its largest
# value, a mean of the last 10 s above it, is no flight's: a record that says so was edited)
BOUNDED_BY = (("altitude_error_rms_m", "altitude_error_max_abs_m"),
              ("altitude_error_final_abs_m", "altitude_error_max_abs_m"),
              ("airspeed_error_rms_kmh", "airspeed_max_dev_kmh"))


def _at_most(a, b):
    """Whether ``a`` is at most ``b`` where both are numbers (within the rounding of a record)."""
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b)):
        return True
    try:
        return a <= b * (1 + 1e-6) + 1e-12
    except OverflowError:
        return False


RECORD_FIELDS = ("status", "reason", "wall_s")     # in every task's record, beside its task's own and its results


def frame(records, order):
    """The records as one DataFrame whose columns come in ``order`` (any other after them, sorted),
    whatever the order of each record's keys: one read back from the file and one flown again hold
    theirs differently, and a CSV's columns followed the first record's."""
    import pandas as pd

    df = pd.DataFrame(records)
    return df[[c for c in order if c in df] + sorted(c for c in df if c not in order)]


REASON_MAX_CHARS = 10000        # the longest reason this tool writes is a few hundred characters


# Beyond any metric this tool writes, in any of its units: a flight's errors are bounded by the
# envelope it ends at and its commands (at most 20 km of altitude, hundreds of km/h, degrees), its
# times by the longest flight (10 h) and a study's wall clock, a margin by its search's range. A
# record beyond it (1e308, hand-edited) is not this tool's: it would overflow the heat maps.
METRIC_MAX = 1e9
# Tighter, by the unit a metric's name ends in: an angle's deviation or a surface's deflection is
# never beyond a whole turn; an airspeed's deviation never beyond 10 000 km/h (the fastest stock
# model's envelope is a fifth of it); an altitude error never beyond 100 km (envelopes end at 20 km).
UNIT_MAX = {"_deg": 360.0, "_kmh": 1e4, "_m": 1e5}


def _metric(v, key=""):
    """A metric this tool writes: a finite number from 0 to :data:`METRIC_MAX`, or to its unit's
    bound (:data:`UNIT_MAX`, by the end of its ``key``); an integer beyond a float is not one, nor
    is -0.0: no metric is computed as one, and it is written "-0"."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    top = next((m for unit, m in UNIT_MAX.items() if key.endswith(unit)), METRIC_MAX)
    try:
        return math.isfinite(v) and 0 <= v <= top and math.copysign(1.0, v) > 0
    except OverflowError:          # 10**400, valid JSON, beyond every float
        return False


class Record:
    """The JSON-lines file of finished tasks."""

    def __init__(self, path):
        self.path = Path(path)
        self.dropped = 0

    def done(self, tasks=None, valid=None):
        """{key: record} of every complete, valid line; repairs the file first.

        A line is dropped (and its task flown again) when it is torn, not JSON (NaN and infinities
        included: the writer never writes them), nested beyond reason, not a table with a string
        ``key``, or, given ``tasks``, when its key is none of theirs or one of its values disagrees
        with its task's (the same altitude, controller, seed...), or ``valid(record)`` is false.
        """
        if self.path.is_symlink():         # appending through it would write outside the folder
            raise OutputError(f"{self.path}: --resume: is a symbolic link, not this study's own record; give a new "
                              "--out, or --force to start again")
        if not self.path.exists():
            return {}
        if not self.path.is_file():
            raise OutputError(f"{self.path}: --resume: is not a file; give a new --out, or --force to start again")
        links = self.path.stat().st_nlink
        if links > 1:                      # a hard link (a cp -al snapshot): appending would change the other name's too
            raise OutputError(f"{self.path}: --resume: is a hard link ({links} names for one file), so appending to it "
                              "would change a file outside this study; copy the folder with cp -a, or give a new "
                              "--out")
        raw = self.path.read_bytes()
        if raw and not raw.endswith(b"\n"):            # torn by a kill mid-write: cut it off
            cut = raw.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(cut)
                f.flush()
                os.fsync(f.fileno())
            raw = raw[:cut]
            self.dropped += 1
        by_key = {t["key"]: t for t in tasks} if tasks is not None else None
        out, bad, seen = {}, 0, {}
        for raw_line in raw.split(b"\n"):
            try:                           # the writer writes UTF-8: a line that is not is not its
                line = raw_line.decode("utf-8")
            except UnicodeDecodeError:
                bad += 1
                continue
            if not line.strip():
                continue
            rec = _parse(line)
            if rec is None or (by_key is not None and not _matches(rec, by_key.get(rec["key"]))) or \
                    (valid is not None and not valid(rec)):
                bad += 1
                continue
            seen[rec["key"]] = seen.get(rec["key"], 0) + 1
            out[rec["key"]] = rec
        for key, n in seen.items():        # one task recorded twice: the writer never does; which counts
            if n > 1:                      # cannot be known, so neither does, and the task is flown again
                del out[key]
                bad += n
        if bad:                  # rewritten without them, atomically, under a temporary name of its own
            from ..outputs.results import replace_text

            replace_text(self.path, "".join(json.dumps(r, sort_keys=True) + "\n" for r in out.values()))
            self.dropped += bad
        return out

    def append(self, rec):
        from ..outputs.results import strict

        reason = rec.get("reason")
        if isinstance(reason, str) and len(reason) > REASON_MAX_CHARS:   # never a record its reader drops
            cut = f"... (cut: {len(reason)} characters in all)"
            rec = {**rec, "reason": reason[:REASON_MAX_CHARS - len(cut)] + cut}
        line = json.dumps(strict(rec), sort_keys=True, allow_nan=False) + "\n"
        # never through a symbolic link (O_NOFOLLOW): the record stays inside the study's folder
        fd = None
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o666)
            size = os.fstat(fd).st_size
            with open(fd, "a", encoding="utf-8", closefd=False) as f:
                try:
                    f.write(line)
                    f.flush()
                    os.fsync(f.fileno())
                except OSError:            # a full disk: the part written is taken back, never left torn
                    try:
                        os.ftruncate(fd, size)
                    except OSError:
                        pass
                    raise
        except OSError as exc:             # the record is named, not left nameless
            if exc.filename is None:
                exc.filename = str(self.path)
            raise
        finally:
            if fd is not None:
                os.close(fd)


class Progress:
    """``[####    ] 12/40 done, 30 s elapsed, 70 s left`` on stderr, only where stderr is a terminal."""

    def __init__(self, total, done=0, what="tasks", stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.total, self.done, self.what = total, done, what
        self.t0 = time.perf_counter()
        self.start = done
        self.show()

    def show(self):
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        new = self.done - self.start
        rate = new / el if el > 0 and new else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        bar = "#" * int(30 * self.done / max(self.total, 1))
        tail = f", {el:4.0f} s elapsed, {left:4.0f} s left" if math.isfinite(left) else ""
        self.stream.write(f"\r  [{bar:<30s}] {self.done}/{self.total} {self.what}{tail}   ")
        self.stream.flush()

    def step(self):
        self.done += 1
        self.show()

    def close(self):
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def client_for(workers, scheduler=None, scheduler_timeout=5.0):
    """A Dask client: on an existing scheduler (reached within the timeout, or a one-line
    RuntimeFault naming it), or on a new local cluster of ``workers`` processes."""
    from dask.distributed import Client

    if scheduler is not None:
        try:
            _answers(scheduler, scheduler_timeout)
            return Client(scheduler, timeout=scheduler_timeout), None
        except Exception as exc:           # noqa: BLE001 refused, silent, or not Dask at all
            raise RuntimeFault(
                f"--scheduler = {scheduler!r}: {_not_answered(exc, scheduler_timeout)}; start one with "
                "'dask scheduler' or leave --scheduler out to use local workers (nothing was run or written)") from None
    # silence_logs 50 (critical only): a worker's heartbeat that races the scheduler's shutdown logs a
    # traceback at ERROR; a task's own failure is in its record, and a lost worker's tasks are retried.
    cluster = local_cluster(workers, silence_logs=50)
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def _start_resource_tracker():
    """multiprocessing's resource tracker, started here rather than by the cluster's first worker:
    it is started with SIGINT blocked, which is then unblocked in the thread that started it (the
    cluster's event loop, whose threads spawn the workers), and at an interrupted exit (no
    finalisers run: :func:`acrc_jsb.cli.entry`) it removes the workers' semaphores with a two-line
    "leaked semaphore objects" warning, for what is its job: quieted in its environment."""
    from multiprocessing import resource_tracker

    quiet = "ignore::UserWarning:multiprocessing.resource_tracker"
    before = os.environ.get("PYTHONWARNINGS")
    os.environ["PYTHONWARNINGS"] = quiet if not before else f"{before},{quiet}"
    try:
        resource_tracker.ensure_running()
    finally:
        if before is None:
            del os.environ["PYTHONWARNINGS"]
        else:
            os.environ["PYTHONWARNINGS"] = before


def local_cluster(workers, silence_logs):
    """A Dask LocalCluster of ``workers`` processes, one thread each, whose worker processes (and
    multiprocessing's resource tracker) never see Ctrl-C or a hang-up. A terminal's Ctrl-C and
    SIGHUP go to its whole process group: each worker raised KeyboardInterrupt and printed two
    tracebacks, and a tracker killed by SIGHUP a dozen, before this process's one line. SIGINT and
    SIGHUP are blocked while the cluster starts: its event-loop thread, which spawns every worker
    (the nanny's restarts too), inherits the block, and so does each worker process; this process's
    own signal of that time is raised when the start is done (the cluster then closed).

    ``dashboard_address=":0"``: the scheduler's HTTP server on a free port (Dask starts one even
    without a dashboard; on its default 8787, a second study at once printed Dask's four-line port
    warning)."""
    import signal
    import threading

    from dask.distributed import LocalCluster

    held = [] if threading.current_thread() is not threading.main_thread() else \
        [x for x in (signal.SIGINT, getattr(signal, "SIGHUP", None)) if x is not None
         and x not in signal.pthread_sigmask(signal.SIG_BLOCK, [])]
    if held:        # the tracker inherits SIGHUP blocked (its own start unblocks only SIGINT and SIGTERM)
        signal.pthread_sigmask(signal.SIG_BLOCK, held)
    cluster = None
    try:
        _start_resource_tracker()
        if held:
            signal.pthread_sigmask(signal.SIG_BLOCK, held)       # SIGINT again: the tracker's start unblocked it
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=silence_logs)
        if held:
            held, was = [], held
            signal.pthread_sigmask(signal.SIG_UNBLOCK, was)     # a Ctrl-C or hang-up of the start: raised here
        return cluster
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    finally:
        if held:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, held)


def _not_answered(exc, timeout_s):
    """Why ``--scheduler`` is no scheduler, in words: nothing answered in time, or something that is
    not Dask did (its reply read as a Dask frame: a length of exabytes is a MemoryError, other bytes
    other errors, none of them a connection's)."""
    if isinstance(exc, OSError):            # refused, unreachable, or silent: distributed says TimeoutError
        return f"no Dask scheduler answered within {timeout_s:g} s"
    return "something answers at that address, but not as a Dask scheduler (its reply is no Dask message)"


def _answers(scheduler, timeout_s):
    """Ask the scheduler who it is, the whole exchange within ``timeout_s``: a Client's own timeout
    covers the connection, not a peer that accepts it and never answers (it would wait for ever).
    Asked from a thread of its own, so that a caller's running event loop (a notebook) is no matter."""
    import asyncio
    import concurrent.futures

    from distributed.core import rpc

    async def identity():
        async with rpc(scheduler, timeout=timeout_s) as r:
            return await r.identity()

    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pool.submit(asyncio.run, asyncio.wait_for(identity(), timeout_s)).result()


def digest(paths):
    """A short fingerprint of input files (their absolute names and bytes; ``paths`` may be what
    :func:`file_digests` read of them): a study's spec holds it, so that --resume refuses a folder
    whose scenario, suite or aircraft files have changed since (the same file named another way,
    ``x.toml`` or ``./x.toml`` or its absolute path, is the same)."""
    import hashlib

    h = hashlib.sha256()
    for p, d in sorted((paths if isinstance(paths, dict) else file_digests(paths)).items()):
        h.update(p.encode() + b"\0" + d.encode())
    return h.hexdigest()[:16]


def model_digest(aircraft, aircraft_dir=None, *also):
    """:func:`digest` of the files that define how an aircraft flies
    (:func:`acrc_jsb.sim.airframe.model_files`), and of ``also`` (a scenario's file): what a
    process keeps of a model (its check, its design point) is keyed on it, not on the paths."""
    from ..sim import airframe as AF

    return digest([*also, *AF.model_files(AF.find(aircraft, aircraft_dir))])


def file_digests(paths):
    """{absolute path: the SHA-256 of its bytes, or "(absent)"} of input files."""
    import hashlib

    out = {}
    for x in paths:
        p = os.path.abspath(str(x))
        out[p] = hashlib.sha256(Path(p).read_bytes()).hexdigest() if Path(p).is_file() else "(absent)"
    return out


@functools.lru_cache(maxsize=1)
def code_digest():
    """A fingerprint of this package's source (every module's name and bytes): a worker that runs
    other code (another checkout on its PYTHONPATH, another version) computes other metrics."""
    import hashlib

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


class InputsDiffer(Exception):
    """A worker does not see a study's input files as the process that checked them did."""


_SEEN_ON_THIS_WORKER = set()


class Checked:
    """A task function that checks that it flies the study as the submitting process checked it.

    Once per process: the same package source (:func:`code_digest`); the same folders to find an
    aircraft in (:func:`airframe.search_roots`: another checkout's would fly its own files); the
    kernel's environment variables readable; every controller's element importable (a plug-in's
    module on the worker's path). Before and after every task: the study's
    input files at the same absolute paths, with the same bytes (a worker in another folder would fly
    something else; a file edited while the study runs would give a study of two versions under the
    first one's fingerprint, which --resume would call finished). Either raises
    :class:`InputsDiffer`, which stops the study; a task during which a file changed is not recorded."""

    def __init__(self, fn, files, controllers=()):
        from ..sim.airframe import search_roots

        self.fn, self.controllers = fn, tuple(controllers)
        self.expected = dict(files) if isinstance(files, dict) else file_digests(files)
        self.code = code_digest()
        self.roots = search_roots()
        self.token = (tuple(sorted(self.expected.items())), self.controllers, self.code,
                      tuple(sorted(self.roots.items())))

    def _where(self):
        import socket

        return f"on the worker at {socket.gethostname()} (pid {os.getpid()})"

    def _same_files(self):
        here = file_digests(self.expected)
        for p, d in self.expected.items():
            if here[p] != d:
                what = "missing" if here[p] == "(absent)" else "a different file"
                raise InputsDiffer(f"{self._where()}, {p} is {what}")

    def __call__(self, task):
        self._same_files()
        if self.token not in _SEEN_ON_THIS_WORKER:
            from ..errors import AcrcError, text_of

            if code_digest() != self.code:   # another checkout or version: its records would mix in unseen
                raise InputsDiffer(f"{self._where()}, acrc-jsb's own code (at {Path(__file__).parents[1]}) is not "
                                   "this process's")
            from ..sim.airframe import search_roots

            for what, here in search_roots().items():
                # another checkout (or JSBSim) with the same code: an aircraft named without a folder
                # would be its own files, which the study's fingerprint never saw
                if here != self.roots[what]:
                    raise InputsDiffer(f"{self._where()}, {what} are at {here}, not at {self.roots[what]} as for "
                                       "this process")
            try:
                from ..control.element import element_class, source_at_import
                from ..control.jit import check_environment

                check_environment()
                for c in self.controllers:
                    if c != "baseline":
                        element_class(c, "--controllers", "--controllers")
            except AcrcError as exc:
                raise InputsDiffer(f"{self._where()}, {text_of(exc)}") from None
            for c in self.controllers:       # the code it flies: imported once, maybe before an edit
                seen = source_at_import(c)
                if seen is not None and seen[0] in self.expected and seen[1] != self.expected[seen[0]]:
                    raise InputsDiffer(f"{self._where()}, the element {c} flies {seen[0]} as it was when that "
                                       "process imported it, not as the study read it; restart the workers")
            _SEEN_ON_THIS_WORKER.add(self.token)
        rec = self.fn(task)
        self._same_files()
        return rec


def _differs(path, exc, expected):
    """The study's fault for a task that raised :class:`InputsDiffer`: an input file edited here while
    the study ran (this process no longer reads what it fingerprinted), or a worker that sees other
    files or another environment."""
    changed = [p for p, d in file_digests(expected).items() if d != expected[p]]
    if changed:
        return _stopped(path, f"{changed[0]} changed while the study ran, so its tasks would fly two versions of its "
                              "inputs", "put the file back and rerun with --resume, or start again with --force")
    return _stopped(path, f"a worker cannot fly the study as this process checked it: {exc}; start the workers where "
                          "the same paths hold the same files, with the same environment (PYTHONPATH, ACRC_JSB_KERNEL)")


def _stopped(record_path, why, rerun="rerun with --resume"):
    """The one-line fault that stops a study, saying truly what it keeps: the record's path where it
    holds what was finished, the study's folder where nothing was recorded yet."""
    path = Path(record_path)
    try:
        recorded = path.is_file() and path.stat().st_size > 0
    except OSError:
        recorded = False
    if recorded:
        return RuntimeFault(f"{path}: {why}; what was finished is recorded there: {rerun}")
    return RuntimeFault(f"{path.parent}: {why}; nothing was recorded yet: {rerun}")


def failure_of(exc, controller, untrimmable=True):
    """(status, reason) a task records for what its flight raised, so that the study's other tasks
    still fly: one of our errors (``untrimmable`` where it is the trim's), a plug-in's own
    KeyboardInterrupt, any other exception of an element (its sys.exit() too); a signal, even one
    that arrived wrapped, is raised again."""
    from ..control.element import stray_interrupt
    from ..errors import AcrcError, ModelFault, described, one_line
    from ..interrupts import reraise_signal

    if isinstance(exc, ModelFault):      # the model's, whatever its text says (a path holding "trim")
        return "failed", one_line(exc)
    if isinstance(exc, AcrcError):
        return ("untrimmable" if untrimmable and "trim" in str(exc) else "failed"), one_line(exc)
    reraise_signal(exc)
    if isinstance(exc, KeyboardInterrupt):
        return "failed", str(stray_interrupt(f"{controller}: the element", exc))
    return "failed", f"an exception while flying: {described(exc)}"


def _could_not_run(path, exc):
    """A task raised on its worker, which a task never does (its failure is its record): the worker
    could not even start it (unpickling it imports this package, and numba, under the worker's own
    environment: NUMBA_NUM_THREADS=0 there was a ValueError), so its environment differs."""
    from ..errors import described

    return _stopped(path, f"a worker could not run a task ({described(exc)}): its environment differs from this "
                          "process's (PYTHONPATH, NUMBA_*, ACRC_JSB_*); start the workers with this one's")


def _lost(path, exc):
    if type(exc).__name__ == "KilledWorker":    # the scheduler's verdict on one task, not on the cluster
        task = getattr(exc, "task", None)
        return _stopped(path, f"one task{f' ({task})' if task is not None else ''} ended every worker process that ran "
                              "it (Dask's KilledWorker): its flight ends the process it runs in (an element that "
                              "exits or kills its process, a crash in native code, memory exhausted); the cluster "
                              "itself was not lost")
    return _stopped(path, f"the Dask cluster was lost during the study ({type(exc).__name__})")


class _Workers:
    """Whether a cluster can still run anything: one with no worker for ``limit`` seconds stops the
    study (a scheduler nobody started workers for, or whose last worker was lost, waits for ever);
    while it has none, one line on stderr says so, once."""

    def __init__(self, client, scheduler, limit, path):
        self.client, self.scheduler, self.limit, self.path = client, scheduler, limit, path
        self.none_since, self.said, self.next_look = None, False, 0.0

    def progressed(self):
        self.none_since = None

    def check(self):
        now = time.monotonic()
        if now < self.next_look:
            return
        self.next_look = now + POLL_S
        try:
            n = len(self.client.scheduler_info().get("workers", {}))
        except Exception as exc:       # noqa: BLE001 the scheduler itself is gone
            raise _lost(self.path, exc) from None
        if n:
            self.none_since = None
            return
        if self.none_since is None:
            self.none_since = now
        where = f"the scheduler at {self.scheduler}" if self.scheduler else "the local cluster"
        if not self.said:
            self.said = True
            print(f"acrc-jsb: {where} has no worker; waiting up to {self.limit:g} s for one", file=sys.stderr,
                  flush=True)
        if now - self.none_since >= self.limit:
            what = (f"start workers with 'dask worker {self.scheduler}' (or raise --scheduler-timeout)"
                    if self.scheduler else "its workers could not be started again")
            raise _stopped(self.path, f"{where} has had no worker for {self.limit:g} s, so nothing can run: {what}")


def reach(scheduler, scheduler_timeout=5.0):
    """Check, before a study writes anything, that ``--scheduler`` answers (a one-line
    :class:`RuntimeFault` within the timeout otherwise), so a wrong address leaves no folder behind."""
    if scheduler is not None:
        client, _ = client_for(0, scheduler, scheduler_timeout)
        client.close()


LOCAL_NO_WORKERS_S = 60.0      # a local cluster's nanny restarts a lost worker: it may have none a while
POLL_S = 1.0                   # how often a study with nothing finished looks at the cluster's workers


def run(tasks, fn, record, workers=2, scheduler=None, scheduler_timeout=5.0, progress=True, what="tasks",
        client=None, valid=None, inputs=(), controllers=(), resume=False):
    """Run every task whose key ``record`` does not hold yet (as a valid record of that task);
    return {key: record} of all tasks.

    ``inputs``, ``controllers``: the study's input files (or what :func:`file_digests` read of them
    when its spec was written) and controllers. Each task checks that the files are still those
    bytes, before and after it flies, and once per worker that it can make every controller
    (:class:`Checked`). A file edited while the study runs, a worker that sees other files, and a
    cluster that has had no worker for ``scheduler_timeout`` seconds (a scheduler of its own:
    :data:`LOCAL_NO_WORKERS_S`) each stop the study with a :class:`RuntimeFault`, what was finished
    recorded."""
    done = record.done(tasks, valid)
    if record.dropped:
        print(f"acrc-jsb: warning: {record.path}: {record.dropped} line(s) dropped (torn, not strict JSON, or not "
              "a record of this study's tasks); their tasks are flown again", file=sys.stderr)
    todo = [t for t in tasks if t["key"] not in done]
    if done:                             # a resume: what it keeps and what it flies, before it flies
        print(f"acrc-jsb: {record.path}: {len(done)} of {len(tasks)} {what} recorded already, kept; "
              f"{len(todo) or 'none'} to {'fly' if todo else 'fly: the summaries are written from the records'}",
              file=sys.stderr)
    elif resume and tasks:               # resumed, and nothing to keep: said, as the count is said otherwise
        print(f"acrc-jsb: {record.path}: no {what} recorded{' (no such file)' if not record.path.exists() else ''}; "
              f"all {len(tasks)} to fly", file=sys.stderr)
    bar = Progress(len(tasks), len(tasks) - len(todo), what) if progress else None
    if todo:
        task_fn = Checked(fn, inputs, controllers) if inputs or controllers else fn
        if workers == 0 and scheduler is None and client is None:
            for t in todo:
                try:
                    rec = task_fn(t)
                except InputsDiffer as exc:
                    raise _differs(record.path, exc, task_fn.expected) from None
                record.append(rec)
                done[rec["key"]] = rec
                if bar:
                    bar.step()
                swallowed = take_swallowed()       # a signal that landed in a __del__ while the task flew
                if swallowed is not None:
                    raise swallowed
        else:
            _on_cluster(todo, task_fn, record, done, bar, workers, scheduler, scheduler_timeout, what, client)
    if bar:
        bar.close()
    return {t["key"]: done[t["key"]] for t in tasks}


def write_whole(write):
    """Write a study's outputs (``write()``, once every task has ended) with SIGINT, SIGTERM and
    SIGHUP held back: its files are one set, so a signal meanwhile leaves all of them written, never
    a new summary beside an old figure; a write that fails (a full disk) leaves all of them as they
    were (:func:`acrc_jsb.outputs.results.one_set`). The signal is raised after the last file, marked
    ``outputs_written``. Returns what ``write`` returns."""
    from ..interrupts import deferred, interrupt_for
    from ..outputs.results import one_set

    pending = []
    with deferred(pending), one_set():     # all renamed into place at the end, or none (a full disk)
        result = write()
    if pending:
        exc = interrupt_for(pending[0])
        exc.outputs_written = True
        raise exc
    return result


def _on_cluster(todo, task_fn, record, done, bar, workers, scheduler, scheduler_timeout, what, client):
    """:func:`run`'s tasks on Dask. The results come with the futures (``with_results``): a result
    is gathered in the background, so one whose worker dies before it is gathered (its task then
    waits to be flown again) never blocks the loop that watches for a cluster with no worker."""
    import logging

    from dask.distributed import as_completed

    own = client is None
    cluster = None
    if own:
        client, cluster = client_for(workers, scheduler, scheduler_timeout)
    # Dask's own log lines (a lost scheduler's "Failed to reconnect"; "Task exception was never
    # retrieved" of a gather left waiting when the study stops): the study says it in one
    quiet = {name: logging.getLogger(name).level for name in ("distributed.client", "distributed.core",
                                                              "distributed.comm", "distributed.batched", "asyncio",
                                                              "tornado.application")}   # a lost scheduler's callbacks
    for name in quiet:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        futures = [client.submit(task_fn, t, key=f"{what}-{t['key']}", pure=False) for t in todo]
        limit = scheduler_timeout if scheduler is not None else LOCAL_NO_WORKERS_S
        watch = _Workers(client, scheduler, limit, record.path)
        finished = as_completed(futures, with_results=True, raise_errors=False)
        while not finished.is_empty():
            batch = finished.next_batch(block=False)
            if not batch:
                watch.check()
                time.sleep(POLL_S / 20)
                continue
            for fut, res in batch:
                # a task never raises (its failure is its record): an error is Dask's, or InputsDiffer
                exc = res[1] if fut.status == "error" else res if isinstance(res, BaseException) else None
                if isinstance(exc, InputsDiffer):
                    raise _differs(record.path, exc, task_fn.expected) from None
                if exc is not None and fut.status == "error" and \
                        not type(exc).__module__.startswith(("distributed", "asyncio", "concurrent")):
                    raise _could_not_run(record.path, exc) from None
                if exc is not None:         # the scheduler lost, the future cancelled, its workers killed
                    raise _lost(record.path, exc) from None
                record.append(res)
                done[res["key"]] = res
                watch.progressed()
                if bar:
                    bar.step()
                swallowed = take_swallowed()       # a signal that landed in a __del__ here
                if swallowed is not None:
                    raise swallowed
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
            import gc

            gc.collect()                    # the left gathers' "never retrieved" lines, while quiet
        for name, level in quiet.items():
            logging.getLogger(name).setLevel(level)
