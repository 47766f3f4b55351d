"""Signals at any moment: SIGTERM raised like Ctrl-C, and sections that must finish once started.

:func:`install` makes SIGTERM raise :class:`acrc_jsb.errors.Terminated` (a KeyboardInterrupt), so
every path that keeps what was flown on Ctrl-C keeps it on SIGTERM too. :func:`deferred` holds
both signals back while the outputs are written: a signal that arrives then is raised as soon as
the writing is done, so a folder is never left half-written by an interrupt.
"""
from __future__ import annotations

import contextlib
import signal
import sys
import threading

from .errors import HungUp, Terminated

SIGNALS = (signal.SIGINT, signal.SIGTERM) + ((signal.SIGHUP,) if hasattr(signal, "SIGHUP") else ())


def interrupt_for(signum):
    """The exception a signal stands for, carrying the signal's number (``signum``)."""
    if signum == getattr(signal, "SIGHUP", None):
        exc = HungUp()
    else:
        exc = Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()
    exc.signum = signum
    return exc


def is_signal(exc):
    """Whether the KeyboardInterrupt ``exc`` stands for a signal. Where this module's handlers are
    installed every signal's carries its number, so one without is code's own ``raise
    KeyboardInterrupt`` (an adaptive element's: a failure of that element, not an interrupt); where
    SIGINT is ignored (a job started in the background by a shell) no signal raises one, so none is
    a signal; elsewhere (the API without :func:`install`) any is taken for Ctrl-C."""
    return getattr(exc, "signum", None) is not None or \
        signal.getsignal(signal.SIGINT) not in (_raise, signal.SIG_IGN)


def reraise_signal(exc):
    """Raise the signal's interrupt that ``exc`` is, or that it was raised from (a signal inside a
    native call, JSBSim's, or an import arrives wrapped: "returned a result with an exception set");
    anything else returns, for the caller to report as the failure it is."""
    intr = interrupt_in_chain(exc)
    if intr is not None and is_signal(intr):
        raise intr


def interrupt_in_chain(exc):
    """The Ctrl-C or SIGTERM an exception is or was raised from (``__cause__`` / ``__context__``), if any."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


_RAISED = []        # the signals this module's handlers have raised, in order


def _raise(signum, frame):
    _RAISED.append(signum)
    raise interrupt_for(signum)


def raised_count():
    """How many signals this module's handlers have raised so far in this process."""
    return len(_RAISED)


def swallowed_since(count):
    """The interrupt of a signal raised since :func:`raised_count` gave ``count`` (None if none): code
    that is not ours (an element) may catch the KeyboardInterrupt a signal raised inside it and go
    on; the harness raises it again once that code returns."""
    return interrupt_for(_RAISED[-1]) if len(_RAISED) > count else None


def interrupt_behind(exc, count=0):
    """The signal's interrupt behind the exception ``exc``: the one it is or was raised from
    (:func:`interrupt_in_chain`), or, where a library turned it into an exception of its own with no
    chain (numpy's C code imports into an ``ImportError``: "PyCapsule_Import could not import module
    'datetime'"), the signal a handler raised since :func:`raised_count` gave ``count``; or None."""
    intr = interrupt_in_chain(exc)
    return intr if intr is not None else swallowed_since(count)


_SWALLOWED = []     # signals whose interrupt Python could only ignore (raised inside a __del__)


def note_swallowed(exc):
    """Keep the interrupt of a signal that landed where Python ignores every exception (a ``__del__``
    that numba's or llvmlite's objects run, reported to ``sys.unraisablehook``), to be honoured at
    the next point that can (:func:`take_swallowed`)."""
    _SWALLOWED.append(exc)


def take_swallowed():
    """The first interrupt :func:`note_swallowed` kept and nothing has honoured yet, or None."""
    if not _SWALLOWED:
        return None
    exc = _SWALLOWED[0]
    _SWALLOWED.clear()
    return exc


def install():
    """SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt, Terminated and HungUp (main thread only; a
    signal ignored at the start stays ignored: a hang-up under nohup, Ctrl-C for a job a script
    starts in the background); returns the handlers they had, for :func:`restore`."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    old = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS:
        if not _stays_ignored(s, old[s]):
            signal.signal(s, _raise)
    return old


def _stays_ignored(signum, handler):
    """A signal ignored when the program started stays ignored, as Python itself leaves an ignored
    SIGINT (``nohup`` ignores SIGHUP; a shell script's ``cmd &`` ignores SIGINT)."""
    return handler == signal.SIG_IGN


@contextlib.contextmanager
def tagged_ctrl_c():
    """Within the block, Ctrl-C raises KeyboardInterrupt as it does by default, carrying its signal's
    number, so that :func:`is_signal` tells it from code's own ``raise KeyboardInterrupt`` (for the
    API, which does not take over the caller's other signals). Only where the caller left Python's
    default handler in place, in the main thread."""
    mine = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if mine:
        signal.signal(signal.SIGINT, _raise)
    try:
        yield
    finally:
        if mine:
            signal.signal(signal.SIGINT, signal.default_int_handler)


@contextlib.contextmanager
def handlers_kept(who="code that is not ours", changed=None):
    """Within the block, code that is not ours (a plug-in element being made) may change the
    handlers of SIGINT, SIGTERM and SIGHUP and the signal mask; afterwards they are what they were,
    so Ctrl-C still keeps what was flown (main thread only). A signal that code held back with the
    mask (``signal.pthread_sigmask``) and that arrived meanwhile is taken, not raised here, where it
    would cost what the block made: it is kept (:func:`note_swallowed`) and honoured at the next
    point that can, after the flight. A changed handler or mask is named in ``changed`` (a list)
    or, without one, in a warning naming ``who``."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in KEPT_SIGNALS}
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    timers = {t: signal.getitimer(t) for t in TIMERS}
    try:
        yield
    finally:                       # (None: a handler set outside Python, which cannot be set back from here)
        moved = [signal.Signals(s).name for s, h in old.items() if h is not None and signal.getsignal(s) != h]
        ticking = [t for t, was in timers.items() if was == (0.0, 0.0) and signal.getitimer(t) != was]
        for t in ticking:          # a timer of its own: stopped before its signal's default is back (SIGVTALRM's
            signal.setitimer(t, 0.0)   # and SIGPROF's end the process: everything flown was lost)
        restore({s: h for s, h in old.items() if h is not None})
        what = ([f"the handler{'s' if len(moved) > 1 else ''} of {', '.join(moved)}"] if moved else []) + \
            (["the signal mask"] if _mask_back(mask) else []) + \
            ([f"the interval timer{'s' if len(ticking) > 1 else ''} {', '.join(TIMERS[t] for t in ticking)} (stopped)"]
             if ticking else [])
        if what:
            if changed is not None:
                changed.extend(what)
            else:
                try:
                    print(f"acrc-jsb: warning: {who} changed {' and '.join(what)}; put back", file=sys.stderr)
                except (OSError, ValueError):
                    pass


def _kept_signals():
    """Every signal whose handler Python can set (SIGPIPE's default, set by a plug-in, killed a run
    whose reader went away, with nothing kept), save those Python does not own at start (None)."""
    out = []
    for s in sorted(signal.valid_signals()):
        if s in (signal.SIGKILL, signal.SIGSTOP):
            continue
        try:
            signal.getsignal(s)
            out.append(signal.Signals(s))
        except (ValueError, OSError):      # a real-time signal with no name
            continue
    return tuple(out)


KEPT_SIGNALS = _kept_signals()
TIMERS = {signal.ITIMER_REAL: "ITIMER_REAL", signal.ITIMER_VIRTUAL: "ITIMER_VIRTUAL", signal.ITIMER_PROF: "ITIMER_PROF"}


def _mask_back(mask):
    """Put the signal mask back to ``mask``; whether it had changed. The signals it held back that
    are pending are taken first (``sigtimedwait``), so none is delivered here: the first is kept."""
    now = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    if now == mask:
        return False
    held = (set(now) - set(mask)) & set(SIGNALS)
    waiting = sorted(held & signal.sigpending())
    for s in waiting:
        signal.sigtimedwait([s], 0)
    if waiting:
        note_swallowed(interrupt_for(waiting[0]))
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    return True


def restore(old):
    for s, h in old.items():
        signal.signal(s, h)


@contextlib.contextmanager
def deferred(pending=None):
    """Within the block, SIGINT, SIGTERM and SIGHUP are recorded, not raised. Afterwards the first is raised,
    or, where the caller passes a list as ``pending``, appended to it for the caller to raise."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raise_after = pending is None
    pending = [] if pending is None else pending
    old = {s: signal.getsignal(s) for s in SIGNALS}

    def record(signum, frame):
        pending.append(signum)
    for s in SIGNALS:
        if not _stays_ignored(s, old[s]):
            signal.signal(s, record)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if pending and raise_after:
        _raise(pending[0], None)
