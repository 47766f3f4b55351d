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
    except BaseException as exc:        # a signal while the modules were read (it may arrive wrapped)
        intr = interrupts.interrupt_in_chain(exc)
        if intr is None:
            raise
        from .errors import exit_status_of_interrupt

        try:
            print("acrc-jsb: interrupted; nothing was flown yet", file=sys.stderr, flush=True)
        except (OSError, ValueError, AttributeError):
            pass
        os._exit(exit_status_of_interrupt(intr))    # a half-read module is not finalised
    return cli.entry()


if __name__ == "__main__":
    sys.exit(entry())
