"""Process state that code which is not ours (a plug-in element, its module) may change and the
harness relies on afterwards: :func:`kept` puts it back, with a warning that names what changed."""
from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def kept(who):
    """Within the block, code that is not ours may change the working folder, ``sys.stdout`` and
    ``sys.stderr``, the descriptors 0 to 2 and those of the harness's locks, the builtins, the resource
    limits, the umask, the signal handlers and the signal mask; afterwards they are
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


_GONE = object()


def _high_copy(fd):
    """A copy of ``fd`` numbered high, out of reach of a loop that closes the first few hundred."""
    try:
        import fcntl
        import resource

        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
        low = 1000 if soft == resource.RLIM_INFINITY or soft > 1100 else max(3, soft - 100)
        return fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, low)
    except (ImportError, OSError, ValueError):
        return os.dup(fd)


def _harness_fds():
    """The descriptors the harness relies on after a flight: 0 to 2, and those of the locks it holds
    on its output folders (a plug-in's ``os.close`` of every descriptor from 3 closed the run's lock:
    the folder was written, and the run then failed on releasing it, exit 3, "nothing was left
    half-written"). Others (a Dask worker's sockets, opened and closed by its own threads meanwhile)
    are not the harness's to put back."""
    from .outputs.results import held_lock_fds

    return sorted({0, 1, 2, *held_lock_fds()})


def _limits():
    """{name: (resource, (soft, hard))} of every resource limit this system has (none without ``resource``)."""
    try:
        import resource
    except ImportError:
        return {}
    out, seen = {}, set()
    for name in dir(resource):               # one name for each (RLIMIT_OFILE is RLIMIT_NOFILE, sorted after it)
        res = getattr(resource, name)
        if name.startswith("RLIMIT_") and res not in seen:
            seen.add(res)
            try:
                out[name] = (res, resource.getrlimit(res))
            except (OSError, ValueError):
                pass
    return out


def _closed(stream):
    """Whether ``stream`` can no longer be written: closed, or detached from its buffer (reading
    ``closed`` then raises)."""
    try:
        return bool(getattr(stream, "closed", False))
    except ValueError:
        return True


def _cwd():
    try:
        return os.getcwd()
    except OSError:                  # a working folder removed under us: nothing to go back to
        return None


class ProcessState:
    """What an element (code that is not ours) could change in the process that the harness relies
    on after the flight: the working folder (an ``os.chdir`` would send every relative path written
    later, the run's folder, a study's records, elsewhere), ``sys.stdout`` and ``sys.stderr`` (closed
    or replaced: the results could not be printed) and the descriptors 0 to 2 beneath them (an
    ``os.close(1)``), those of the locks the harness holds on its folders, the builtins (an
    ``open`` replaced), the resource limits (a file size limit: nothing could be written), the
    umask (the outputs' modes). Each is put back afterwards, with a warning that names it. Other
    modules' functions a plug-in rewrites (``json.dumps``, ``os.replace``) are not: it is code run in
    the harness's process, as trusted as the harness's own. The signal handlers are
    :func:`acrc_jsb.interrupts.handlers_kept`'s."""

    def __init__(self):
        self.changed = []             # what changed that is put back elsewhere (the signal mask)
        self.cwd, self.streams = _cwd(), (sys.stdout, sys.stderr)
        self.recursion_limit = sys.getrecursionlimit()   # 30 from a plug-in failed every controller after it
        self.was_closed = [_closed(s) for s in self.streams]
        self.umask = os.umask(0)
        os.umask(self.umask)
        self.fds = {}
        for fd in _harness_fds():     # 0 to 2 beneath the streams, and the locks the harness holds
            try:
                self.fds[fd] = (_high_copy(fd), os.fstat(fd), os.get_inheritable(fd))
            except OSError:           # not open when the flight began (a run started with >&-): left so
                pass
        import builtins

        self.builtins = dict(vars(builtins))   # builtins.open = None cost the folder every flight was written to
        self.limits = _limits()                # a plug-in's RLIMIT_FSIZE of 1000 bytes cost the same

    def restore(self, who):
        changed, lost, kept_low = self.changed, [], []
        import builtins
        import faulthandler

        faulthandler.cancel_dump_traceback_later()   # a watchdog it armed: no query says so, and the harness
        # arms none (one left armed dumped stack traces onto stderr through the writing of the results)

        names = vars(builtins)
        moved = sorted(k for k in set(names) | set(self.builtins)
                       if names.get(k, _GONE) is not self.builtins.get(k, _GONE))
        for k in moved:
            if k in self.builtins:
                setattr(builtins, k, self.builtins[k])
            else:
                delattr(builtins, k)
        if moved:
            changed.append(f"builtins.{', builtins.'.join(moved)}" if len(moved) <= 3 else f"{len(moved)} builtins")
        for name, (res, was) in self.limits.items():
            import resource

            if resource.getrlimit(res) != was:
                try:
                    resource.setrlimit(res, was)
                    changed.append(f"the resource limit {name}")
                except (OSError, ValueError):      # a hard limit lowered: only a privileged process may raise it
                    kept_low.append(name)
        if sys.getrecursionlimit() != self.recursion_limit:
            sys.setrecursionlimit(self.recursion_limit)
            changed.append("the recursion limit")
        for fd, (copy_fd, st, inheritable) in self.fds.items():
            try:
                now = os.fstat(fd)
                same = (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino)
            except OSError:
                same = False
            try:
                if not same:
                    os.dup2(copy_fd, fd, inheritable=inheritable)
                    changed.append(f"file descriptor {fd}")
            except OSError:           # its copy closed too (a loop over every descriptor): gone
                lost.append(str(fd))
            try:
                os.close(copy_fd)
            except OSError:
                pass
        for (name, fd), s, was_closed in zip((("stdout", 1), ("stderr", 2)), self.streams, self.was_closed):
            if getattr(sys, name) is not s:                              # replaced: the one it was
                setattr(sys, name, s)
                changed.append(f"sys.{name}")
            if _closed(s) and not was_closed:           # closed or detached: a new one on its descriptor
                try:
                    setattr(sys, name, os.fdopen(os.dup(fd), "w", buffering=1, encoding=getattr(s, "encoding", None),
                                                 errors=getattr(s, "errors", None)))
                    changed.append(f"sys.{name} (closed)")
                except (OSError, ValueError, LookupError):
                    pass
        now = os.umask(self.umask)
        if now != self.umask:
            changed.append(f"the umask (back to {self.umask:03o})")
        not_back = []                 # what could not be put back: said apart from what was
        if self.cwd is not None and _cwd() != self.cwd:
            try:
                os.chdir(self.cwd)
                changed.append(f"the working folder (back to {self.cwd})")
            except OSError as exc:
                not_back.append(f"changed the working folder, which cannot be changed back to {self.cwd} "
                                f"({exc.strerror or exc})")
        if kept_low:
            not_back.append(f"lowered the hard resource limit{'s' if len(kept_low) > 1 else ''} "
                            f"{', '.join(kept_low)}, which this process may not raise again: what follows runs under "
                            f"{'them' if len(kept_low) > 1 else 'it'}")
        if lost:
            not_back.append(f"closed file descriptor{'s' if len(lost) > 1 else ''} {', '.join(lost)} and the "
                            f"cop{'ies' if len(lost) > 1 else 'y'} kept of {'them' if len(lost) > 1 else 'it'}, which "
                            "cannot be put back")
        for text in ([f"changed {', '.join(changed)}; put back"] if changed else []) + not_back:
            try:
                print(f"acrc-jsb: warning: {who} {text}", file=sys.stderr)
            except (OSError, ValueError):     # a stderr that was broken before the flight too
                pass
