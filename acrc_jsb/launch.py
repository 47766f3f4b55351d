"""The console script's first lines: the signal handlers go in before the command-line module and
its imports are read (about 0.1 s, longer on a loaded machine), so a Ctrl-C or SIGTERM in that
moment is one line and its status (130, 143, 129), not a traceback. The work itself is
:func:`acrc_jsb.cli.entry`."""
import os
import sys


def entry():
    from . import interrupts

    interrupts.install()
    try:
        from . import cli
    except BaseException as exc:        # a signal while the modules were read (it may arrive wrapped,
        intr = interrupts.interrupt_behind(exc)       # or turned into an ImportError with no chain)
        if intr is None:
            raise
        _leave(intr)
    intr = interrupts.swallowed_since(0)    # one a library's `except ImportError:` took for a missing module
    if intr is not None:
        _leave(intr)
    return cli.entry()


def _leave(intr):
    from .errors import exit_status_of_interrupt

    try:
        print("acrc-jsb: interrupted; nothing was flown yet", file=sys.stderr, flush=True)
    except (OSError, ValueError, AttributeError):
        pass
    os._exit(exit_status_of_interrupt(intr))    # a half-read module is not finalised


if __name__ == "__main__":
    sys.exit(entry())
