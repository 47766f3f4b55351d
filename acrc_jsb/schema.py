"""Declared schemas: every input table's keys, types, units, ranges and defaults, in one place each.

A :class:`Table` declares the fields of one input table (a scenario's ``[initial]``, an adaptive
element's settings, a suite, a profile section); :meth:`Table.check` validates a document against
it and fills the defaults, raising the project's one-line error (``file: field = value: what is
allowed``) on the first problem. The same declarations generate the key reference in
``docs/scenarios.md`` (:func:`markdown`) and the documents the property-based tests draw.

Why a schema of our own rather than a validation library: the declarations stay plain data that
the documentation and the tests read, the messages keep the project's one-line form, and it costs
no dependency (pydantic would add one and its messages would need rewriting anyway).
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field

from .errors import ScenarioError, did_you_mean, one_line_repr

REQUIRED = object()          # a field with this default must be given
RESOLUTION = 1e-9            # a number's finest step, as a part of its range (Number.resolution)
ABSENT = object()            # an optional field without a default: left out of the result


def _show(value, limit=60):
    text = one_line_repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class Invalid(Exception):
    """Raised by a field's check: what is allowed (the caller adds file, field and value)."""


@dataclass(frozen=True)
class Field:
    default: object = ABSENT
    doc: str = ""
    unit: str = ""

    def check(self, value):
        raise NotImplementedError

    def describe(self):
        return ""

    @property
    def required(self):
        return self.default is REQUIRED


@dataclass(frozen=True)
class Number(Field):
    lo: float | None = None
    hi: float | None = None
    integer: bool = False
    above: bool = False            # lo is exclusive: the value must be greater than lo
    # the smallest magnitude other than 0 that is taken: finer values act as 0 and are refused, not
    # silently flown as nothing (1e-300 of an authority, a noise, a mass). Default: RESOLUTION of the
    # field's range (a field whose range is unbounded has none)
    resolution: float | None = None

    @property
    def finest(self):
        if self.resolution is not None or self.integer:
            return self.resolution
        bounds = [abs(b) for b in (self.lo, self.hi) if b is not None]
        return max(bounds) / round(1.0 / RESOLUTION) if len(bounds) == 2 and max(bounds) > 0 else None

    def check(self, value):
        import numbers

        # numbers.Real: numpy's scalars too (np.int64(4) from a notebook), never a boolean
        if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
            raise Invalid("must be a whole number" if self.integer else "must be a number")
        try:                           # a 400-digit integer is beyond every range, and beyond a float
            value = int(value) if isinstance(value, numbers.Integral) else float(value)
            finite = math.isfinite(value)
        except OverflowError:
            raise Invalid(f"allowed {self.describe_range()}") from None
        if not finite:                 # 1e400 in a file or --set reads as inf: said, as the value is named inf
            raise Invalid("must be finite" + ("" if math.isnan(value) else
                                              f" (inf, or a number beyond the largest float, about "
                                              f"{sys.float_info.max:.1e}, which reads as inf)"))
        if self.integer and int(value) != value:
            raise Invalid("must be a whole number")
        if (self.lo is not None and (value <= self.lo if self.above else value < self.lo)) or \
                (self.hi is not None and value > self.hi):
            raise Invalid(f"allowed {self.describe_range()}")
        finest = self.finest
        if finest and value != 0 and abs(value) < finest:
            zero = self.lo is not None and self.lo <= 0 <= (self.hi if self.hi is not None else 0) and not (
                self.above and self.lo == 0)
            raise Invalid(f"is finer than this field resolves ({number_text(finest)}, a {RESOLUTION:g} part of its range), so "
                          f"it would act as {'0' if zero else 'nothing'}; give {'0 or ' if zero else ''}a magnitude of at "
                          f"least {number_text(finest)}")
        return int(value) if self.integer else float(value)

    def describe_range(self):
        """The range in words; an open end is "or more" / "or less" (every number is finite: "0 to
        inf" read as if inf were taken)."""
        lo = None if self.lo is None else number_text(self.lo)
        hi = None if self.hi is None else number_text(self.hi)
        if self.above:
            return f"above {lo}" + ("" if hi is None else f" up to {hi}")
        if lo is None and hi is None:
            return "any finite value"
        if hi is None:
            return f"{lo} or more"
        if lo is None:
            return f"{hi} or less"
        return f"{lo} to {hi}"

    def describe(self):
        return ("whole number" if self.integer else "number") + f", {self.describe_range()}"


@dataclass(frozen=True)
class Boolean(Field):
    def check(self, value):
        if type(value).__module__ == "numpy" and type(value).__name__ in ("bool_", "bool"):
            value = bool(value)                  # numpy's, from a notebook, as numpy's numbers are accepted
        if not isinstance(value, bool):
            raise Invalid("must be true or false")
        return value

    def describe(self):
        return "true or false"


@dataclass(frozen=True)
class Text(Field):
    choices: tuple = ()
    pattern: str = ""              # a regular expression the whole text must match
    pattern_doc: str = ""
    max_len: int = 200

    def check(self, value):
        if not isinstance(value, str):
            raise Invalid("must be a string" + (f": one of {', '.join(self.choices)}" if self.choices else ""))
        if self.choices and value not in self.choices:
            hint = did_you_mean(value, self.choices)
            raise Invalid(f"{hint}allowed: {', '.join(self.choices)}")
        if len(value) > self.max_len:
            raise Invalid(f"at most {self.max_len} characters")
        if self.pattern and not re.fullmatch(self.pattern, value):
            raise Invalid(self.pattern_doc or f"must match {self.pattern}")
        if self.pattern == ONE_LINE and not value.isprintable():   # invisible ones too: a zero-width space,
            raise Invalid(self.pattern_doc)                        # a tag character, a noncharacter
        return value

    def describe(self):
        if self.choices:
            return "one of " + ", ".join(f"`{c}`" for c in self.choices)
        return "text" + (f" ({self.pattern_doc})" if self.pattern_doc else "")


# one line of printable text: none of the breaks str.splitlines() splits at (\n, \r, \v, \f, the
# file, group and record separators, NEL, the line and paragraph separators), no other control
# character (C0 with the tab, DEL, C1: a NUL, an escape sequence, a bell went raw into report.html),
# and none of the marks that reorder text as it is shown (Unicode's Bidi_Control: U+061C,
# U+200E/F, U+202A-E, U+2066-9: an override made report.html show other words than the file held)
ONE_LINE = "[^\x00-\x1f\x7f-\x9f\u2028\u2029\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]*"
ONE_LINE_DOC = ("one line of printable text: no line breaks, tabs, control characters, direction marks or invisible "
                "characters (Python's str.isprintable)")


@dataclass(frozen=True)
class ListOf(Field):
    item: Field = None
    min_len: int = 0
    max_len: int = 1000
    increasing: bool = False       # strictly increasing items (an interval [low, high])
    unique: bool = False

    def check(self, value):
        if not isinstance(value, list):
            raise Invalid("must be a list")
        if not self.min_len <= len(value) <= self.max_len:
            n = self.min_len if self.min_len == self.max_len else f"{self.min_len} to {self.max_len}"
            raise Invalid(f"must have {n} items")
        out = []
        for i, v in enumerate(value):
            try:
                out.append(self.item.check(v))
            except Invalid as exc:
                raise Invalid(f"item {i} ({_show(v)}) {exc}") from None
        if self.increasing and any(b <= a for a, b in zip(out, out[1:])):
            raise Invalid("must increase: [low, high] with high > low")
        if self.unique and len(set(map(repr, out))) != len(out):
            raise Invalid("names an item twice")
        return out

    def describe(self):
        n = f"{self.min_len}" if self.min_len == self.max_len else f"{self.min_len}-{self.max_len}"
        extra = (", increasing" if self.increasing else "") + (", no repeats" if self.unique else "")
        return f"list of {n} ({self.item.describe()}{extra})"


def interval(default, lo=None, hi=None, doc="", unit=""):
    """A ``[low, high]`` pair of numbers within [lo, hi]."""
    return ListOf(default=default, item=Number(lo=lo, hi=hi), min_len=2, max_len=2, increasing=True, doc=doc,
                  unit=unit)


@dataclass(frozen=True)
class Table(Field):
    fields: dict = field(default_factory=dict)
    open_keys: bool = False        # keys beyond the declared ones are passed through unchecked
    omit_when_absent: bool = False  # absent: left out of the result (else filled with its defaults)

    def check(self, value):        # a nested table checked without a source: used by ListOf
        if not isinstance(value, dict):
            raise Invalid("must be a table")
        return self.validate("", "", value)

    def describe(self):
        return "table"

    def validate(self, source, prefix, doc, fill=True, cls=ScenarioError):
        """Check ``doc`` (a dict) against the fields; return it with the defaults filled in."""
        if not isinstance(doc, dict):
            raise cls(f"{source}: {prefix.rstrip('.') or 'document'} = {_show(doc)}: must be a table")
        out = {}
        for key, val in doc.items():
            f = self.fields.get(key)
            if f is None:
                if self.open_keys:
                    out[key] = val
                    continue
                hint = did_you_mean(key, self.fields).strip() or f"allowed keys: {', '.join(self.fields)}"
                raise cls(f"{source}: {prefix}{key} = {_show(val)}: unknown key; {hint}")
            if isinstance(f, Table):
                out[key] = f.validate(source, f"{prefix}{key}.", val, fill, cls)
                continue
            if isinstance(f, ListOf) and isinstance(f.item, Table) and isinstance(val, list):
                if not f.min_len <= len(val) <= f.max_len:
                    raise cls(f"{source}: {prefix}{key} = {_show(val)}: must have {f.min_len} to {f.max_len} items")
                out[key] = [f.item.validate(source, f"{prefix}{key}[{i}].", v, fill, cls) for i, v in enumerate(val)]
                continue
            try:
                out[key] = f.check(val)
            except Invalid as exc:
                raise cls(f"{source}: {prefix}{key} = {_show(val)}: {exc}") from None
        for key, f in self.fields.items():
            if key not in out and f.required:
                raise cls(f"{source}: {prefix}{key} = (not given): is required")
        for key, f in self.fields.items():
            if key in out:
                continue
            if fill and isinstance(f, Table) and not f.omit_when_absent:
                out[key] = f.validate(source, f"{prefix}{key}.", {}, fill, cls)
            elif fill and f.default is not ABSENT:
                out[key] = _copy(f.default)
        return out

    def defaults(self):
        return self.validate("defaults", "", {})


def _copy(v):
    return [_copy(x) for x in v] if isinstance(v, list) else dict(v) if isinstance(v, dict) else v


def markdown(table: Table, title, prefix=""):
    """The key reference of a table as a Markdown table (for docs/scenarios.md): a heading, the
    table's doc (and whether it is required), one row per key, then each sub-table the same way."""
    rows = [f"#### `{title}`", ""]
    note = " ".join(x for x in (table.doc, "(required)" if table.required else "") if x)
    if note:
        rows += [_cell(note), ""]
    leaves = []
    subs = []
    for key, f in table.fields.items():
        if isinstance(f, Table):
            subs.append((key, f))
            continue
        default = "required" if f.required else "-" if f.default is ABSENT else f"`{_toml(f.default)}`"
        if isinstance(f, ListOf) and isinstance(f.item, Table):
            n = f"{f.min_len}" if f.min_len == f.max_len else f"{f.min_len} to {f.max_len}"
            kind = f"list of {n} tables, each a `[[{prefix}{key}]]`"
        else:
            kind = f.describe()
        leaves.append(f"| `{prefix}{key}` | {_cell(kind)} | {_cell(f.unit or '-')} | {_cell(default)} | {_cell(f.doc)} |")
    if leaves:
        rows += ["| key | type and allowed values | unit | default | meaning |", "| --- | --- | --- | --- | --- |", *leaves]
    text = "\n".join(rows).rstrip("\n") + "\n"
    for key, f in subs:
        text += "\n" + markdown(f, f"{title}.{key}" if title else key)
    return text


def _cell(text):
    """Text for a Markdown table cell: a '|' would end the cell, a line break the row."""
    return " ".join(str(text).split()).replace("|", "\\|")


def number_text(x):
    """A bound as written: whole numbers exactly (2147483647, not 2.14748e+09), others as the
    shortest text that reads back as the bound (pi/2 as 1.5707963267948966, not 1.5708, which is above it)."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e16 else repr(float(x))


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return format(v, "g") if isinstance(v, float) else str(v)


def toml_text(v):
    """``v`` written as TOML reads it back exactly (``true``, not Python's ``True``; a float's every
    digit): for a message that tells the user what to write."""
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_text(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_text(x)}" for k, x in v.items()) + "}"
    return repr(float(v)) if isinstance(v, float) else str(v)


STEP_ULPS = 16    # how far (in units of a float's last place) two numbers may be and still be one


def within_rounding(a, b):
    """Whether ``a`` and ``b`` are one number written or computed two ways: equal within a float's
    own rounding (:data:`STEP_ULPS` units in the last place of the larger), not within a tolerance
    that would swallow a number written otherwise (10.000000001 is not 10)."""
    return abs(a - b) <= STEP_ULPS * math.ulp(max(abs(a), abs(b)))


def whole_steps(t_s, rate_hz):
    """The whole number of steps at ``rate_hz`` that the time ``t_s`` is, or None where it is none.
    A time within a float's own rounding of a step is that step (0.1 * 3 s is step 3 at 10 Hz, a few
    units in the last place off); one further off was written as another time and is no step:
    10.000000001 s is not step 1000 at 100 Hz, though within a ten-millionth of a step of it, and
    was flown as it in silence."""
    n = round(t_s * rate_hz)
    return n if within_rounding(t_s, n / rate_hz) else None


def same_time(a_s, b_s):
    """Whether two times (each on a step, :func:`whole_steps`) are one step: equal within a float's
    rounding (1.0 and 1.0000000000000002 s are both step 100 at 100 Hz, and not ==)."""
    return within_rounding(a_s, b_s)


def whole_multiple(rate_hz, of_hz):
    """The whole number of times ``of_hz`` goes into ``rate_hz`` (the simulation steps of one
    control step), or None where it is none: as :func:`whole_steps`, within a float's own rounding
    (a control_hz of 100/3 as written, 33.333333333333336, is a third of 100 Hz; 50.0000000001 is
    not half of it, though within a billionth of it)."""
    n = round(rate_hz / of_hz)
    return n if n >= 1 and within_rounding(of_hz * n, rate_hz) else None


def step_time(n, rate_hz):
    """The time of step ``n`` at ``rate_hz``, written so that it is read back as that step: :g's six
    digits are not (9.57143 s is no step at 7 Hz, and was suggested as one)."""
    t = n / rate_hz
    for digits in range(6, 18):
        shown = f"{t:.{digits}g}"
        if whole_steps(float(shown), rate_hz) == n:
            return shown
    return repr(t)
