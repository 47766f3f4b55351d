"""Process state that code which is not ours (a plug-in element, its module) may change and the
harness relies on afterwards: :func:`kept` puts it back, with a warning that names what changed."""
from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def kept(who):
    """Within the block, code that is not ours may change the working folder, ``sys.stdout`` and
    ``sys.stderr``, the descriptors 1 and 2, the umask, the signal handlers and the signal mask; afterwards they are
    what they were, and one line on stderr says what ``who`` changed."""
    from .interrupts import handlers_kept

    state = ProcessState()
    try:
        with handlers_kept(who, state.changed), no_exit(who):
            yield
    finally:
        state.restore(who)


@contextlib.contextmanager
def no_exit(who):
    """Within the block, ``os._exit`` called in this thread is ``who``'s failure
    (:class:`acrc_jsb.errors.ElementError`), not the process's end: a plug-in's ``os._exit(0)`` in
    mid-flight ended a run with status 0, nothing written and the flights before it lost. Another
    thread's call (a Dask worker's own) exits as ever. What else ends a process (a signal it sends
    itself, a crash in native code, ``posix._exit``) cannot be caught here."""
    import threading

    real, me, pid = os._exit, threading.get_ident(), os.getpid()

    def refused(status):
        if threading.get_ident() != me or os.getpid() != pid:    # another thread's, or a forked child's own
            real(status)                                         # (multiprocessing ends every child so)
        from .errors import ExitRefused

        raise ExitRefused(f"{who} called os._exit({status!r}), which would end the process there, with a status "
                          "that says nothing of what happened and what was flown lost; an element may not end the "
                          "process")

    try:                                 # set inside: a signal at any moment leaves the real one in place
        os._exit = refused
        yield
    finally:
        os._exit = real


def _cwd():
    try:
        return os.getcwd()
    except OSError:                  # a working folder removed under us: nothing to go back to
        return None


class ProcessState:
    """What an element (code that is not ours) could change in the process that the harness relies
    on after the flight: the working folder (an ``os.chdir`` would send every relative path written
    later, the run's folder, a study's records, elsewhere), ``sys.stdout`` and ``sys.stderr`` (closed
    or replaced: the results could not be printed) and the descriptors 1 and 2 beneath them (an
    ``os.close(1)``), the umask (the outputs' modes). Each is put back afterwards, with a warning
    that names it. The signal handlers are :func:`acrc_jsb.interrupts.handlers_kept`'s."""

    def __init__(self):
        self.changed = []             # what changed that is put back elsewhere (the signal mask)
        self.cwd, self.streams = _cwd(), (sys.stdout, sys.stderr)
        self.recursion_limit = sys.getrecursionlimit()   # 30 from a plug-in failed every controller after it
        self.was_closed = [getattr(s, "closed", False) for s in self.streams]
        self.umask = os.umask(0)
        os.umask(self.umask)
        self.fds = {}
        for fd in (1, 2):
            try:
                self.fds[fd] = (os.dup(fd), os.fstat(fd))
            except OSError:           # not open when the flight began (a run started with >&-): left so
                pass

    def restore(self, who):
        changed = self.changed
        if sys.getrecursionlimit() != self.recursion_limit:
            sys.setrecursionlimit(self.recursion_limit)
            changed.append("the recursion limit")
        for fd, (copy_fd, st) in self.fds.items():
            try:
                now = os.fstat(fd)
                same = (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino)
            except OSError:
                same = False
            if not same:
                os.dup2(copy_fd, fd)
                changed.append(f"file descriptor {fd}")
            os.close(copy_fd)
        for (name, fd), s, was_closed in zip((("stdout", 1), ("stderr", 2)), self.streams, self.was_closed):
            if getattr(sys, name) is not s:                              # replaced: the one it was
                setattr(sys, name, s)
                changed.append(f"sys.{name}")
            if getattr(s, "closed", False) and not was_closed:           # closed: a new one on its descriptor
                try:
                    setattr(sys, name, os.fdopen(os.dup(fd), "w", buffering=1, encoding=getattr(s, "encoding", None),
                                                 errors=getattr(s, "errors", None)))
                    changed.append(f"sys.{name} (closed)")
                except (OSError, ValueError, LookupError):
                    pass
        now = os.umask(self.umask)
        if now != self.umask:
            changed.append(f"the umask (back to {self.umask:03o})")
        if self.cwd is not None and _cwd() != self.cwd:
            try:
                os.chdir(self.cwd)
                changed.append(f"the working folder (back to {self.cwd})")
            except OSError as exc:
                changed.append(f"the working folder, which cannot be changed back to {self.cwd} "
                               f"({exc.strerror or exc})")
        if changed:
            try:
                print(f"acrc-jsb: warning: {who} changed {', '.join(changed)}; put back", file=sys.stderr)
            except (OSError, ValueError):     # a stderr that was broken before the flight too
                pass
