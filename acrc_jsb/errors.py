"""The project's errors: one base type, one subclass per kind of problem, and the exit statuses.

Every message names the file, the field, the value and what is allowed, on one line, so that the
command line can print it as it is. Exit statuses (README, "Exit statuses"):

* 0: done; 1: done, and the result is a failure the command exists to find (evaluate: a retrofit
  does harm; regression: a metric moved);
* 2: bad input (:class:`AcrcError` but :class:`RuntimeFault`): nothing was flown, nothing written;
* 3: a fault while running (:class:`RuntimeFault`: a write failed, JSBSim stopped, a scheduler
  did not answer): what was complete is kept, nothing half-written is left in place;
* 130 (SIGINT) and 143 (SIGTERM): interrupted; what was flown is kept in ``DIR.partial``.
"""
EXIT_BAD_INPUT = 2
EXIT_RUNTIME_FAULT = 3
EXIT_SIGINT = 130
EXIT_SIGTERM = 143
EXIT_SIGHUP = 129              # the terminal closed (128 + SIGHUP)
EXIT_INTERRUPTED = (EXIT_SIGHUP, EXIT_SIGINT, EXIT_SIGTERM)


class AcrcError(Exception):
    """Base of every error the project raises on purpose."""


class ScenarioError(AcrcError, ValueError):
    """A scenario file, or a command-line value standing in for one, is wrong."""


class AircraftError(AcrcError):
    """An aircraft cannot be found or loaded, or a property it should have is missing."""


class ModelFault(AircraftError):
    """The aircraft model failed as it ran: JSBSim could not evaluate a part of it in mid-flight (a
    part switched on reads a property nothing defines). The model's fault, not a controller's: a
    run, an evaluation or a sweep that meets it exits 3 with its flights written (a study finds it
    in its records' reasons by :func:`is_model_fault_reason`)."""


MODEL_FAULT_WORDS = "JSBSim cannot evaluate this model as it runs"     # in every ModelFault's text


def is_model_fault_reason(reason):
    """Whether a study's record's reason is a :class:`ModelFault`'s, as the harness writes it: the
    model's XML, then :data:`MODEL_FAULT_WORDS` and where. An element's own exception that says the
    words is recorded as "an exception while flying: ...", and stays the element's failure."""
    import re

    return re.match(r"(?!an exception while flying: ).*?\.xml: " + re.escape(MODEL_FAULT_WORDS) + r" \(",
                    str(reason or ""), re.S) is not None


def name_too_long(path, strerror):
    """The words for a path given with a name longer than the file system takes (ENAMETOOLONG):
    bad input, the path shortened where it is long."""
    path = str(path)
    shown = path if len(path) <= 200 else f"{path[:120]}...({len(path)} characters)"
    return f"{shown}: {strerror}: a name in it is longer than the file system takes (255 bytes)"


class TrimError(AcrcError):
    """JSBSim's trimmer cannot find a steady state at the requested condition."""


class ElementError(AcrcError):
    """An adaptive element broke its protocol (a parameter norm that is not a finite number of 0 or
    more, a parameter count that is not a whole number of 0 or more, a KeyboardInterrupt it raised
    itself with no signal): its controller fails, the others still fly."""


class ExitRefused(ElementError):
    """An element's ``os._exit()``, taken as its failure (:func:`acrc_jsb.process_state.no_exit`)."""


class SimulationError(AcrcError):
    """JSBSim refused a step or an initial condition."""


class OutputError(AcrcError):
    """An output folder cannot be written as asked (it exists, or it is not a folder)."""


class RuntimeFault(AcrcError):
    """Something failed while running, not in the input: a write (the disk is full, the folder
    became read-only), the JSBSim executive, an unreachable scheduler. Exit status 3."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that every path that keeps what was flown
    on Ctrl-C keeps it on SIGTERM too (exit status 143 instead of 130)."""


class HungUp(Terminated):
    """SIGHUP (the terminal that started the run closed): kept like SIGTERM, exit status 129."""


def exit_status_of_interrupt(exc):
    return EXIT_SIGHUP if isinstance(exc, HungUp) else EXIT_SIGTERM if isinstance(exc, Terminated) else EXIT_SIGINT


def field_error(source, field, value, allowed, cls=ScenarioError):
    """Build the project's one-line message: ``source: field = value: allowed`` (a value whose repr
    spans lines, a numpy array's, on one)."""
    return cls(f"{source}: {field} = {one_line_repr(value)}: {allowed}")


def one_line_repr(value):
    """``repr(value)`` on one line (a numpy array's spans several), with no memory address."""
    text = without_address(repr(value))
    return " ".join(text.split()) if "\n" in text else text


def without_address(text):
    """``text`` less the memory addresses of default reprs (``<generator object f at 0x7f...>`` is
    ``<generator object f>``): a message that reaches a result file is the same on every run."""
    import re

    return re.sub(r" at 0x[0-9a-fA-F]+(?=>)", "", text)


def did_you_mean(name, known):
    """``"did you mean 'x'? "`` for the nearest of ``known``, or ``""`` when none is near."""
    import difflib

    same = [k for k in known if str(k).casefold() == str(name).casefold()]     # 'ACRC' for 'acrc'
    near = same or difflib.get_close_matches(str(name), list(known), n=1)
    return f"did you mean {near[0]!r}? " if near else ""


def unknown_key(source, field, value, known, what="unknown key", allowed="allowed", cls=ScenarioError):
    """The error for a key that is not in ``known``: the nearest key, or the list of them."""
    hint = did_you_mean(field.rsplit(".", 1)[-1], known).strip() or f"{allowed}: {', '.join(known)}"
    return field_error(source, field, value, f"{what}; {hint}", cls)


def one_line(text):
    """``text`` on one line: its lines (JSBSim's own messages may span several) joined by a space,
    each stripped, the blanks within a line kept (a value or path of two blanks is not another's)."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


MESSAGE_MAX_CHARS = 2000        # of a message from code that is not ours, in a reason, a record, a line


def text_of(exc):
    """``str(exc)`` of an exception raised by code that is not ours (a plug-in's), or a note that it
    has none to give: its ``__str__`` may itself raise, and the message must still be one line, and
    a short one (at most :data:`MESSAGE_MAX_CHARS` of it are kept)."""
    try:
        text = one_line(str(exc))
    except BaseException:          # noqa: B036 a __str__ that raises anything, even SystemExit
        return "(its message cannot be shown: its __str__ raises)"
    if len(text) > MESSAGE_MAX_CHARS:
        text = f"{text[:MESSAGE_MAX_CHARS]}... (cut: {len(text)} characters in all)"
    return text


def described(exc):
    """``TypeName: message`` (``TypeName`` alone where the message is empty) of any exception."""
    text = without_address(text_of(exc))
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def shown(value):
    """``repr(value)`` of a value from code that is not ours, or its type's name where its
    ``__repr__`` raises."""
    try:
        return one_line_repr(value)
    except Exception:              # noqa: BLE001
        return f"a {type(value).__name__}"


SMALLEST_FLOAT = 5e-324      # the smallest positive float (a subnormal); a number written below it reads as 0


def reads_as_zero(literal):
    """Whether a number as written (``1e-400``, ``0.000...1``) reads as 0 though it is not: below
    the smallest float. ``0``, ``-0.0`` and ``0e5`` are 0 as written."""
    text = str(literal).replace("_", "").strip()
    try:
        value = float(text)
    except ValueError:
        return False
    return value == 0.0 and any(c in "123456789" for c in text.lower().split("e")[0])


class ReadsAsZero(ValueError):
    """A TOML float literal below the smallest float (raised from :func:`toml_float`)."""


def toml_float(literal):
    """``tomllib``'s ``parse_float``: the float, refusing one that reads as 0 though written
    otherwise (TOML reads ``1e-400`` as 0.0, and a gain switched off in silence)."""
    if reads_as_zero(literal):
        raise ReadsAsZero(literal)
    return float(literal)


def reads_as_zero_words(literal):
    return (f"{literal}: a number so small that it reads as 0 (below the smallest float, about {SMALLEST_FLOAT:.1e}); "
            "give it as 0, or the number meant")
