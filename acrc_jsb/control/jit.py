"""One implementation of every law: compiled by numba where it is installed, plain Python where not.

Every control law of the project (baseline, retrofit error machinery, Chebyshev and network
elements) is written once, as a small function decorated with :func:`njit` that works on named
records (numpy structured arrays of shape ``(1,)``, see :func:`records`) and plain vectors. With
numba (``pip install -e '.[fast]'``) the functions are compiled and the whole control step is one
compiled call per simulation step; without it, or with ``ACRC_JSB_KERNEL=python``, the very same
functions run interpreted (much slower, same numbers: ``tests/test_step.py``).

Compiled code is cached once per user, never inside the package (which may be read-only):
``$ACRC_JSB_CACHE_DIR``, else ``$XDG_CACHE_HOME/acrc-jsb``, else ``~/.cache/acrc-jsb``, in a
sub-folder named by a hash of this package's control sources, so that a changed law is never
served from a stale cache (numba itself does not notice changes in the functions a cached function
calls). Setting ``NUMBA_CACHE_DIR`` yourself overrides all of this.
"""
from __future__ import annotations

import errno
import hashlib
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REQUESTED = os.environ.get("ACRC_JSB_KERNEL") or "auto"        # set but empty: as unset
KERNELS = {"auto": "numba where installed", "python": "the laws as plain Python"}


def _environment_problem():
    """What is wrong with the environment variables that choose the kernel, as one line (or None).
    A value numba cannot read would otherwise be ignored with a traceback of numba's own."""
    if REQUESTED not in KERNELS:
        return (f"environment: ACRC_JSB_KERNEL = {REQUESTED!r}: allowed "
                + ", ".join(f"{k!r} ({v})" for k, v in KERNELS.items()) + "; unset or empty: 'auto'")
    flag = os.environ.get("NUMBA_DISABLE_JIT")
    if flag is not None:                      # set but empty too: numba itself then prints a traceback
        try:
            int(flag)
        except ValueError:
            return (f"environment: NUMBA_DISABLE_JIT = {flag!r}: allowed an integer (0: compile; 1: the laws "
                    "as plain Python, as ACRC_JSB_KERNEL=python)")
    for name in ("ACRC_JSB_CACHE_DIR", "NUMBA_CACHE_DIR"):     # blanks alone: a folder named so, where it runs
        value = os.environ.get(name)
        if value and not value.strip():
            return f"environment: {name} = {value!r}: blanks alone are no folder's name; give a folder, or unset it"
    return None


PROBLEM = _environment_problem()

# every ACRC_JSB_* variable something reads: the tool, and the test suite (its hypothesis settings)
VARIABLES = ("ACRC_JSB_KERNEL", "ACRC_JSB_CACHE_DIR", "ACRC_JSB_DEBUG", "ACRC_JSB_HYPOTHESIS_EXAMPLES",
             "ACRC_JSB_HYPOTHESIS_RANDOM")


DEBUG_ON, DEBUG_OFF = ("1", "true", "yes", "on"), ("", "0", "false", "no", "off")


def debug_on():
    """Whether ``ACRC_JSB_DEBUG`` asks for JSBSim's own output (hidden otherwise): 1, true, yes or
    on; any other value leaves it hidden (a value that is neither is warned about)."""
    return os.environ.get("ACRC_JSB_DEBUG", "").strip().lower() in DEBUG_ON


def environment_warnings():
    """One line for each ACRC_JSB_* variable nothing reads (a misspelt ACRC_JSB_KERNAL would
    otherwise change nothing, unseen), naming the closest one, and for an ``ACRC_JSB_DEBUG`` that
    is neither on nor off (``ACRC_JSB_DEBUG=0`` once switched it on)."""
    from ..errors import did_you_mean

    out = [f"environment: {name} is not a variable acrc-jsb reads, so it changes nothing; "
           f"{did_you_mean(name, VARIABLES)}known: {', '.join(VARIABLES[:3])}"
           for name in sorted(os.environ) if name.startswith("ACRC_JSB_") and name not in VARIABLES]
    unknown = [n for n in sorted(os.environ) if n.startswith("NUMBA_")]
    known = _numba_variables() if unknown else set()
    out += [f"environment: {name} is not a variable numba reads, so it changes nothing; "
            f"{did_you_mean(name, sorted(known))}".rstrip("; ")
            for name in unknown if known and name not in known]
    debug = os.environ.get("ACRC_JSB_DEBUG", "")
    if debug.strip().lower() not in DEBUG_ON + DEBUG_OFF:
        out.append(f"environment: ACRC_JSB_DEBUG = {debug!r}: allowed {', '.join(DEBUG_ON)} (JSBSim's own output "
                   f"shown) or {', '.join(repr(v) for v in DEBUG_OFF)} (hidden); taken as off")
    return out


def _numba_variables():
    """The NUMBA_* names numba reads (its configuration's, then any its own files name), or an empty
    set where numba is not installed: a misspelt ``NUMBA_DISABLE_JITT`` changes nothing, unseen."""
    import importlib.util
    import re

    spec = importlib.util.find_spec("numba")
    if spec is None or not spec.submodule_search_locations:
        return set()
    root = Path(list(spec.submodule_search_locations)[0])
    pattern = re.compile(r"NUMBA_[A-Z0-9_]+")
    try:
        names = set(pattern.findall((root / "core" / "config.py").read_text(errors="replace")))
        if any(n.startswith("NUMBA_") and n not in names for n in os.environ):
            for path in root.rglob("*.py"):
                names |= set(pattern.findall(path.read_text(errors="replace")))
    except OSError:
        return set()
    return names


def check_environment():
    """Raise the one-line error of :data:`PROBLEM` (bad input: exit 2), before anything is done."""
    if PROBLEM:
        from ..errors import ScenarioError

        raise ScenarioError(PROBLEM)


def _source_hash():
    h = hashlib.sha256()
    for p in sorted(HERE.glob("*.py")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir():
    """The per-user folder the compiled kernels are cached in (created on first use)."""
    base = os.environ.get("ACRC_JSB_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "acrc-jsb")
    return Path(base) / f"numba-{_source_hash()}"


def _writable_cache():
    """The cache folder, created, if this user can write it; else None, and one line on stderr
    (the kernels are then compiled in every process, about 10 s, and nothing else changes)."""
    try:
        folder = Path(os.environ.get("NUMBA_CACHE_DIR") or cache_dir())
        if folder.exists() and not folder.is_dir():     # mkdir would say 'File exists' of a file named as the folder
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(folder))
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return folder
    except (OSError, RuntimeError) as exc:       # RuntimeError: no home folder to be found (or one too deep)
        # the variable that chose the folder is the one to change (NUMBA_CACHE_DIR overrides the others)
        variable = next((v for v in ("NUMBA_CACHE_DIR", "ACRC_JSB_CACHE_DIR", "XDG_CACHE_HOME") if os.environ.get(v)),
                        None)
        where = os.environ[variable] if variable else "~/.cache/acrc-jsb"
        where = where if len(where) <= 200 else f"{where[:120]}...({len(where)} characters)"
        from ..outputs.results import cannot_write_words

        why = cannot_write_words(os.environ[variable] if variable else where, exc) if isinstance(exc, OSError) \
            else str(exc)
        fix = f"set {variable} to a folder you can write" + (
            ", or unset it" if variable == "NUMBA_CACHE_DIR" else "") if variable else \
            "set ACRC_JSB_CACHE_DIR to a folder you can write"
        print(f"acrc-jsb: warning: {where}{f' (from {variable})' if variable else ''}: the compile cache cannot be "
              f"written ({why if len(why) <= 200 else why[:200] + '...'}); compiling without it ({fix})",
              file=sys.stderr)
        return None


def _import_numba():
    """numba, imported; or None and :data:`PROBLEM` set, where its environment variables stop it
    (``NUMBA_NUM_THREADS=0``: a ValueError) or are ignored with numba's ten-line warning holding a
    traceback (``NUMBA_OPT=x``): bad input, one line, exit 2."""
    global PROBLEM
    import re
    import warnings

    from ..errors import described

    given = ", ".join(f"{k} = {v!r}" for k, v in sorted(os.environ.items())
                      if k.startswith("NUMBA_") and k != "NUMBA_CACHE_DIR") or "none"
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        try:
            import numba
        except ImportError:
            raise
        except Exception as exc:              # noqa: BLE001 numba's own check of its environment
            PROBLEM = (f"environment: numba cannot start with this environment ({described(exc)}); the NUMBA_* "
                       f"variables set: {given}")
            return None
    for w in said:
        m = re.match(r"Environment variable '(\w+)' is defined but its associated value '(.*?)' could not be parsed",
                     str(w.message), flags=re.DOTALL)
        if m:
            why = [ln.strip() for ln in str(w.message).splitlines() if ln.strip()]
            PROBLEM = (f"environment: {m.group(1)} = {m.group(2)!r}: numba cannot read it ({why[-1]}); unset it or "
                       "give a value numba takes")
            return None
    return numba


def _numba():
    global CACHE
    if REQUESTED != "auto" or PROBLEM:          # python, or a problem to be reported before any work
        return None
    try:
        import importlib.util

        if importlib.util.find_spec("numba") is None:
            return None
        if not os.environ.get("NUMBA_CACHE_DIR", "x").strip():    # empty: numba takes it as unset and caches
            del os.environ["NUMBA_CACHE_DIR"]                       # beside the package's sources; ours applies
        folder = _writable_cache()
        CACHE = folder is not None
        if "NUMBA_CACHE_DIR" not in os.environ and folder is not None:
            os.environ["NUMBA_CACHE_DIR"] = str(folder)
        numba = _import_numba()
        if numba is None or numba.config.DISABLE_JIT:         # NUMBA_DISABLE_JIT=1: numba hands the functions back as they are
            return None
        if CACHE and numba.config.CACHE_DIR != os.environ["NUMBA_CACHE_DIR"]:
            numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]   # numba was imported before us
        return numba
    except ImportError:
        return None


CACHE = True
_nb = _numba()
COMPILED = _nb is not None
MODE = "numba" if COMPILED else "python"


def njit(func):
    """Compile ``func`` with numba (cached) where numba is installed; return it unchanged where not."""
    if not COMPILED:
        return func
    return _nb.njit(cache=CACHE)(func)


def records(dtype, n=1):
    """A zeroed structured array of ``n`` records with attribute access to its fields.

    The laws take such arrays (``rec[0].field``); a recarray keeps that working when they run as
    plain Python, and numba compiles it as an ordinary structured array.
    """
    return np.zeros(n, dtype).view(np.recarray)


def arg(rec):
    """A record array as a law takes it from Python: a plain structured array where compiled (numba
    types a recarray far more slowly), the recarray itself where the laws run as Python."""
    return np.asarray(rec) if COMPILED else rec


def fast_call(func, *args):
    """``func`` (compiled) as a direct call for these argument types, skipping numba's dispatch.

    The dispatcher resolves the argument types on every call (about 1 us for the control step's
    arguments, measured); the compiled entry point of one signature does not. The arguments given
    here fix the signature; later calls must pass the same types. Plain Python: ``func`` itself.
    """
    if not COMPILED:
        return func
    sig = tuple(_nb.typeof(a) for a in args)
    func.compile(sig)
    try:
        return func.overloads[sig].entry_point
    except (AttributeError, KeyError):      # a numba without this internal: the dispatcher still works
        return func


_announced = set()


def ensure_compiled(func, args, what, stream=None):
    """Compile (or load from the cache) ``func`` for ``args`` before anything is timed.

    Where the cache does not hold it yet, one line on stderr says that this takes a while, once
    per process. Returns the seconds it took.
    """
    if not COMPILED:
        return 0.0
    stream = stream if stream is not None else sys.stderr
    sig = tuple(_nb.typeof(a) for a in args)
    if sig in func.overloads:
        return 0.0
    marker = Path(os.environ["NUMBA_CACHE_DIR"]) / f"{func.__name__}.ready" if CACHE else None
    first = marker is None or not marker.exists()
    if first and what not in _announced:
        _announced.add(what)
        where = f"cached in {marker.parent}" if marker is not None else "not cached"
        print(f"acrc-jsb: compiling {what} once (about 10 s; {where})", file=stream, flush=True)
    t0 = time.perf_counter()
    func.compile(sig)
    took = time.perf_counter() - t0
    if first and marker is not None:
        try:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text(f"{took:.1f} s\n")
        except OSError:
            pass             # a read-only home: compile again next time, nothing else lost
    return took
