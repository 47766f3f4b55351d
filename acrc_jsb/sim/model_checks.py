"""What a model's own files must hold before it flies: its mass balance (point masses too), its
metrics, its tanks' contents and its list of systems, read as JSBSim reads them (a section moved out
with ``file=`` in its file, merged with what is written inline), and the model as JSBSim loaded it
(its inertia tensor and wing, point masses included). Each refusal is one line naming the file and
the element; what JSBSim cannot read is JSBSim's to say. The aerodynamics, engines, thrusters, the
systems' channels and the ground reactions are JSBSim's to read (README, "Where this checking
stops")."""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import airframe as AF
from ..errors import AircraftError, reads_as_zero, reads_as_zero_words


# What a model's XML gives that no airframe can have at or below 0 (JSBSim takes each as written: a
# negative Iyy trimmed nowhere and was blamed on the envelope; a negative empty weight, offset by
# the payload, flew): the principal moments of inertia, the reference geometry; the empty weight
# below 0 (at 0, a model of point masses alone).
PHYSICAL = (("mass_balance/ixx", "the roll moment of inertia", True), ("mass_balance/iyy", "the pitch moment of "
            "inertia", True), ("mass_balance/izz", "the yaw moment of inertia", True),
            ("mass_balance/emptywt", "the empty weight", False), ("metrics/wingarea", "the wing's reference area", True),
            ("metrics/wingspan", "the wing's span", True), ("metrics/chord", "the wing's mean chord", True),
            ("metrics/htailarea", "the horizontal tail's area", False),
            ("metrics/vtailarea", "the vertical tail's area", False))
# What JSBSim reads in those sections (FGAircraft's metrics, FGMassBalance, the ones found in its 60
# stock models, and every model section's <property> declarations and <function>s, FGModelFunctions);
# another element, or a <location> of another name, is read by nothing (a misspelt <htailareaa>, an
# <ixxx>, a location "aerorp"): refused rather than flown as if it counted.
_EVERY_SECTION = ("property", "function", "documentation", "description")
READ_IN = {"metrics": ("wingarea", "wingspan", "chord", "wing_incidence", "htailarea", "htailarm", "vtailarea",
                       "vtailarm", "location") + _EVERY_SECTION,
           "mass_balance": ("ixx", "iyy", "izz", "ixy", "ixz", "iyz", "emptywt", "location", "pointmass")
           + _EVERY_SECTION}
# what FGAerodynamics, FGPropulsion and FGGroundReactions::Load read in their sections (JSBSim 1.3.3;
# FGModel::Upload reads <property> and <function> in each), and an <axis> its functions; an element
# of words alone (no attribute, no element inside, no number: a stock model's <limitation>, <note>)
# is left to be the words it is
SECTION_READS = {"aerodynamics": ("alphalimits", "hysteresis_limits", "aero_ref_pt_shift_x", "axis") + _EVERY_SECTION,
                 "propulsion": ("engine", "tank", "dump-rate", "refuel-rate") + _EVERY_SECTION,
                 "ground_reactions": ("contact",) + _EVERY_SECTION}
AXIS_READS = ("function", "documentation", "description")
METRICS_LOCATIONS = ("AERORP", "EYEPOINT", "VRP")     # the aerodynamic reference point, the pilot's eye, the VRP
POINTMASS_READS = ("weight", "location", "form", "documentation", "description")     # FGMassBalance::AddPointMass
POINTMASS_SHAPES = {"tube": ("radius", "length"), "cylinder": ("radius", "length"),     # its <form shape=...>
                    "sphere": ("radius",), "ball": ("radius",)}                      # and the sizes each reads


def _check_form(where, form):
    """A point mass's ``<form>`` as JSBSim reads it (:data:`POINTMASS_SHAPES`): a shape it knows, the
    sizes that shape reads and no other element, none negative, and a radius above 0 (a form of no
    size adds no inertia: it changes nothing)."""
    shape = form.get("shape")
    head = f"{where}: <mass_balance><pointmass><form{f' shape={chr(34)}{shape}{chr(34)}' if shape is not None else ''}>"
    if shape not in POINTMASS_SHAPES:
        raise AircraftError(f"{head}: JSBSim knows the shapes {', '.join(POINTMASS_SHAPES)} only, and takes another "
                            "as a point, so the form changes nothing; give one of those, or leave it out")
    sizes = POINTMASS_SHAPES[shape]
    for part in form:
        if isinstance(part.tag, str) and part.tag not in sizes + ("documentation", "description"):
            raise AircraftError(f"{head}<{part.tag}>: a {shape} reads {' and '.join(sizes)} only, so it changes "
                                "nothing; leave it out")
    for size in sizes:
        el = form.find(size)
        value = _number(el) if el is not None else 0.0
        if value is None:
            continue
        if value < 0.0 or (size == "radius" and not value > 0.0):
            raise AircraftError(f"{head}<{size}> = {value:g}{' (left out, read as 0)' if el is None else ''}: must be "
                                f"{'above' if size == 'radius' else 'at least'} 0 (a {shape} of "
                                f"{'no radius adds no inertia, so the form changes nothing' if size == 'radius' and value == 0 else 'negative size is no body'}); "
                                "give its size, or leave the form out")


# The sections those values are given in, each of which a model may move out to a file of its own
# (<mass_balance file="mb"/>: JSBSim reads that file's root in its place, with any children written
# inline in the XML before its own), and the elements that may stand more than once within them
# (every other one JSBSim reads once: the first, or for a named <location> the last, so that a second
# copy changed nothing and was said nowhere).
SECTIONS = ("mass_balance", "metrics")
REPEATABLE = ("pointmass", "documentation", "description", "property", "function")
# the sections of a model's XML that JSBSim reads once (the first; a second was silently ignored);
# a <system> may stand many times, but one file twice runs the same parts again, changing nothing
WORDS_ONLY = ("description", "documentation")    # what a system or channel holds that JSBSim only reads as text
ONE_SECTION = ("metrics", "mass_balance", "aerodynamics", "propulsion", "ground_reactions", "flight_control",
               "autopilot", "external_reactions", "buoyant_forces")
# what FGFDMExec::LoadModel reads at the top of a model's XML (JSBSim 1.3.3, as its source and its
# messages, "Aircraft <name> element has problems", say): the sections above, a header, the planet,
# any number of systems, inputs and outputs, and a child; a description is words only
TOP_LEVEL_READS = ONE_SECTION + ("fileheader", "planet", "system", "input", "output", "child") + WORDS_ONLY


@dataclass(frozen=True)
class Section:
    """A section of a model as JSBSim reads it: its element (None where there is none, or its file
    cannot be read), and where it is written, as a message names it (a file, or two)."""

    element: object
    where: str


def section_of(xml_path, root, name):
    """:class:`Section` of a model's section as JSBSim reads it: the first ``<name>`` of the XML, or,
    with ``file=``, the root of the file it names (beside the XML, ``.xml`` added) after the
    children written inline (JSBSim merges the two)."""
    import xml.etree.ElementTree as ET

    el = root.find(name) if root is not None else None
    ref = el.get("file") if el is not None else None
    if not ref:
        return Section(el, str(xml_path))
    path = Path(xml_path).parent / (ref if ref.endswith(".xml") else ref + ".xml")
    moved = AF.xml_root(path) if path.is_file() else None
    moved = moved if moved is not None and moved.tag == name else None
    inline = [c for c in el if isinstance(c.tag, str)]
    if moved is None or not inline:
        return Section(moved, str(path))
    merged = ET.Element(name)
    merged.extend(inline + list(moved))
    return Section(merged, f"{path} (with the <{name}> children written in {Path(xml_path).name} itself)")


def _given_twice(el, where):
    """(the element's path, how many times) of the first element given more than once within ``el``
    (a named <location> by its name too), outside :data:`REPEATABLE`; None where there is none.
    Walked without recursion: an element nested thousands deep (in a <documentation>) is walked
    as any other."""
    def named(c):
        return f"<{c.tag}{f' name=' + chr(34) + c.get('name') + chr(34) if c.get('name') else ''}>"

    stack = [(el, where)]
    while stack:
        node, at = stack.pop()
        seen = {}
        for c in node:
            if isinstance(c.tag, str) and c.tag not in REPEATABLE:
                key = c.tag + (f' name="{c.get("name")}"' if c.tag == "location" and c.get("name") else "")
                seen[key] = seen.get(key, 0) + 1
        twice = next(((k, n) for k, n in seen.items() if n > 1), None)
        if twice:
            return f"{at}<{twice[0]}>", twice[1]
        stack.extend(reversed([(c, at + named(c)) for c in node if isinstance(c.tag, str)]))
    return None


@dataclass(frozen=True)
class PhysicalXml:
    """What :func:`check_physical` found: where the mass balance and the metrics are written, and
    which of :data:`PHYSICAL`'s elements they leave out (JSBSim reads 0)."""

    mass_balance: str
    metrics: str
    absent: frozenset
    point_masses: int = 0
    least_radius: tuple | None = None     # a point-mass form's smallest radius: (m, "value UNIT", shape)


def check_physical(xml_path, systems_dir=None):
    """Refuse a model whose XML gives a moment of inertia, a reference area, span or chord at or
    below 0, or a negative empty weight (:data:`PHYSICAL`), an element of its mass balance or
    metrics twice (:func:`_given_twice`) or one JSBSim does not read there (:func:`_check_section`),
    a section JSBSim reads once, or a system file twice (:func:`_check_sections_and_systems`), or a
    tank's element twice or its contents negative (:func:`_check_tanks`), each found where JSBSim
    reads it (a section moved out to a file of its own is read there, and named). What cannot be
    read is JSBSim's to say. Returns :class:`PhysicalXml`."""
    root = AF.xml_root(xml_path)
    _check_sections_and_systems(xml_path, [e for e in (root if root is not None else []) if isinstance(e.tag, str)],
                                systems_dir)
    sections = {name: section_of(xml_path, root, name) for name in SECTIONS}
    for name, sec in sections.items():
        if sec.element is not None:
            _check_section(name, sec)
    absent = set()
    for where, what, positive in PHYSICAL:
        name, key = where.split("/")
        sec = sections[name]
        el = sec.element.find(key) if sec.element is not None else None
        if el is None:
            absent.add(key)
        value = _number(el)
        if value is not None and not (value > 0.0 if positive else value >= 0.0):
            raise AircraftError(f"{sec.where}: <{where.replace('/', '><')}> = {value:g}: {what} must be "
                                f"{'above' if positive else 'at least'} 0 (no airframe has "
                                f"{'a negative or zero' if positive else 'a negative'} one); give the model's own")
    for name in SECTION_READS:
        _check_read(name, section_of(xml_path, root, name))
    _check_tanks(section_of(xml_path, root, "propulsion"))
    masses = sections["mass_balance"].element
    return PhysicalXml(sections["mass_balance"].where, sections["metrics"].where, frozenset(absent),
                       len(masses.findall("pointmass")) if masses is not None else 0, _least_radius(masses))


M_PER_LENGTH_UNIT = {"FT": 0.3048, "IN": 0.0254, "M": 1.0, "KM": 1000.0}   # JSBSim's lengths; FT where none


def _least_radius(masses):
    """The smallest ``<radius>`` of the point masses' forms in metres, as ``(m, "value UNIT",
    shape)``, or None (no form, or a unit JSBSim is left to refuse)."""
    least = None
    for form in (masses.iterfind("pointmass/form") if masses is not None else ()):
        el = form.find("radius")
        value, unit = _number(el), (el.get("unit") or "FT").strip().upper() if el is not None else "FT"
        if value is not None and unit in M_PER_LENGTH_UNIT:
            m = value * M_PER_LENGTH_UNIT[unit]
            if least is None or m < least[0]:
                least = (m, f"{value:g} {unit}", form.get("shape"))
    return least


def _number(el):
    """An element's text as a number; None where there is no element or its text is no number
    (JSBSim's to say)."""
    try:
        return float((el.text or "").strip()) if el is not None else None
    except ValueError:
        return None


def _named(el):
    """`` name="X"`` of an element that has a name, for a message."""
    return f' name="{el.get("name")}"' if el.get("name") is not None else ""




def _holds_a_part(system):
    """Whether a ``<system>`` written inline gives JSBSim something to load: a ``<property>`` or
    ``<function>`` of its own, or a ``<channel>`` holding a component (a channel of no component,
    or a description alone, loads nothing)."""
    for c in system:
        if not isinstance(c.tag, str):
            continue
        if c.tag in ("property", "function"):
            return True
        if c.tag == "channel" and any(isinstance(g.tag, str) and g.tag not in WORDS_ONLY for g in c):
            return True
    return False


def _check_sections_and_systems(xml_path, tops, systems_dir):
    """The model's top-level elements ``tops``: one JSBSim does not read there
    (:data:`TOP_LEVEL_READS`); a section JSBSim reads once (:data:`ONE_SECTION`) given twice; a
    ``<system>`` that names no file and holds no channel; one system file given twice (found as
    JSBSim finds it: beside the XML, in its Systems folder, then in ``systems_dir``; one file by any
    path or link, by its inode, is one)."""
    from ..errors import did_you_mean

    for e in tops:                         # (a misspelt section is no section: JSBSim passes over it in silence)
        if e.tag not in TOP_LEVEL_READS:
            raise AircraftError(f"{xml_path}: <{e.tag}>: JSBSim reads no such element at the top of a model, so it "
                                f"changes nothing; {did_you_mean(e.tag, TOP_LEVEL_READS)}it reads "
                                f"{', '.join(t for t in TOP_LEVEL_READS if t not in WORDS_ONLY)}")
    for name in ONE_SECTION:
        n = sum(1 for e in tops if e.tag == name)
        if n > 1:
            raise AircraftError(f"{xml_path}: <{name}> is given {n} times: JSBSim reads the first and ignores the "
                                "rest, so all but one change nothing; give it once")
    for e in tops:                         # a system with no file and no part of its own loads nothing
        if e.tag == "system" and not (e.get("file") or "").strip() and not _holds_a_part(e):
            given = f' file="{e.get("file")}"' if e.get("file") is not None else ""
            raise AircraftError(f"{xml_path}: <system{given}{_named(e)}>: names no file and holds no channel with a "
                                "component, nor a <property> or <function> of its own, so it loads nothing and changes "
                                "nothing; give its file, or leave it out")
    systems = {}                           # each system file as found, by its file (an inode: links too)
    bases = [Path(xml_path).parent, Path(xml_path).parent / "Systems"] + ([Path(systems_dir)] if systems_dir else [])
    for e in tops:
        ref = e.get("file") if e.tag == "system" else None
        if ref:
            name = ref if ref.endswith(".xml") else ref + ".xml"      # as the system resolves it (a link's ..)
            found = next((b / name for b in bases if (b / name).is_file()), None)
            key = (found.stat().st_dev, found.stat().st_ino) if found is not None else name
            systems.setdefault(key, []).append(ref)
            loaded = AF.xml_root(found) if found is not None else None     # (one that cannot be read: JSBSim's)
            if loaded is not None and loaded.tag == "system" and not (_holds_a_part(loaded) or _holds_a_part(e)):
                raise AircraftError(f"{found}: <system{_named(loaded)}> (the model's <system file=\"{ref}\">) holds no "
                                    "channel with a component, nor a <property> or <function> of its own, so it loads "
                                    "nothing and changes nothing; give it its parts, or leave it out")
    twice = next((refs for refs in systems.values() if len(refs) > 1), None)
    if twice:
        spelt = f" (as {', '.join(repr(r) for r in twice)})" if len(set(twice)) > 1 else ""
        raise AircraftError(f"{xml_path}: <system file=\"{twice[0]}\"> is given {len(twice)} times{spelt}: JSBSim "
                            "loads the file once for each and runs its parts that many times over; give it once")


BEGINS_AS_NUMBER = re.compile(r"[+-]?\.?\d")          # text meant as a number (no property name begins so)
NOT_FINITE_WORDS = re.compile(r"[+-]?(nan|inf|infinity)", re.I)
TABLE_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")   # a table's entry, as its reader takes it
# elements whose text is a number in every one of JSBSim 1.3.3's own files that has one (its
# aircraft, engines and systems; those that may name a property elsewhere, a rate limit, a lag,
# left out): one holding other text ("one", "28abc") or nothing (<static_friction></static_friction>)
# is no number JSBSim reads; an empty one with a unit="..." is taken for one too
NUMBER_TAGS = frozenset(
    "area atsfc betarangeend bleed bore bore_diameter bsfc builduptime bypassratio cantangle capacity "
    "chord compression-ratio contents cp_factor ct_factor cycles cylinders damping_coeff "
    "damping_coeff_rebound density diameter displacement dynamic_friction emptywt feed flappingmoment "
    "fullness gearratio groundeffectshift hingeoffset htailarea htailarm hysteresis_width idlen1 "
    "idlen2 idlerpm ielumaxtorque inflowlag isp itt_delay ixx ixy ixz iyy iyz izz length "
    "liftcurveslope man-press-lag massmoment max_overpressure max_steer maxhp maxmp maxn1 maxn2 "
    "maxpitch maxpower maxrpm maxstartingtime maxthrottle maxthrust milthrust minmp minpitch minrpm "
    "minthrottle n1idle_max_delay nominalrpm numblades numboostspeeds p_factor pe pitch polarmoment "
    "power psfc radius ram-air-factor ratedaltitude1 ratedaltitude2 ratedboost1 ratedboost2 "
    "ratedpower1 ratedpower2 ratedrpm1 ratedrpm2 reversemaxpower roll rolling_friction sense "
    "slfuelflowmax sloxiflowmax sparkfaildrop spring_coeff starter-rpm starter-torque startern1 "
    "static-friction static_friction stroke takeoffboost temperature tiplossfactor tsfc twist v value "
    "valve_coefficient volumetric-efficiency vtailarea vtailarm weight wing_incidence wingarea "
    "wingspan x_radius xhub y_radius yaw yhub z_radius zhub".split())


def _reads_as_number(text):
    """Whether JSBSim reads ``text`` as the one number it is (decimal: 5.7, -5.7e-1), not a NaN,
    an infinity or one beyond the largest float (1e400: "This number is too large"), a
    hexadecimal, a number with a blank, a comma, a letter or an underscore inside (Python's float()
    takes 1_10)."""
    t = text.strip(" \t\n\r")
    if "_" in t or not t.isascii():     # (Python's float() takes other scripts' digits: '١', '１')
        return False
    try:
        return math.isfinite(float(t))
    except ValueError:
        return False


def _no_number(tag, text):
    """Whether a leaf element's text is meant as a number JSBSim cannot read: a NaN or an infinity
    by name, text that begins as a number and is none (``28abc``, ``0x1C``, ``5.7 7``, ``1e400``),
    or any text but a number in an element that holds one (:data:`NUMBER_TAGS`: ``<sense>one``)."""
    if _reads_as_number(text):
        return False
    return bool(NOT_FINITE_WORDS.fullmatch(text) or BEGINS_AS_NUMBER.match(text.strip()) or tag in NUMBER_TAGS)


NOT_NUMBER_ATTRIBUTES = ("name", "file", "unit", "type", "logic", "lookup", "axis", "frame", "execute", "action")


def _no_number_attribute(tag, key, text):
    """Whether an attribute is meant as a number JSBSim cannot read: ``value=`` of a
    ``<property>`` (its initial value, a number only), or any attribute whose text is a NaN or an
    infinity by name or begins as a number and is none (``value="0x1C"``, ``value="1e400"``); a
    switch's ``<default value="fcs/x"/>`` may name a property."""
    if not text or _reads_as_number(text):
        return False
    return bool(NOT_FINITE_WORDS.fullmatch(text) or BEGINS_AS_NUMBER.match(text) or (tag, key) == ("property", "value"))


def _table_no_number(tok):
    """Whether a table's entry is no number its reader takes: none begins it (``abc``), or the one
    that does is no finite number (``nan``, ``1e400``); a stock table's ``0.0,`` reads as 0.0."""
    m = TABLE_NUMBER.match(tok)
    return NOT_FINITE_WORDS.fullmatch(tok) is not None or m is None or not m.group(0).isascii() or \
        not math.isfinite(float(m.group(0)))


XML_BLANKS = " \t\n\r"         # what XML calls white space, and JSBSim strips (a no-break space is none)


def _xml_strip(text):
    return text.strip(XML_BLANKS)


def _model_texts(paths):
    """Each leaf element's text and each attribute of the XML files ``paths`` outside their words
    (a description, a header, a note), as ``("text", tag, attrs, path, line, raw)`` and
    ``("attr", tag, key, path, line, value)``, each file once, in order. Read with expat, without
    recursion (a file nested thousands deep too); a file it cannot read is passed over (JSBSim's
    to say)."""
    import xml.parsers.expat

    words = set(AF.DESCRIPTIVE_TAGS) | set(WORDS_ONLY) | {"limitation", "note"}
    seen = set()
    for path in paths:
        if Path(path).resolve() in seen:
            continue
        seen.add(Path(path).resolve())
        stack, out = [], []
        parser = xml.parsers.expat.ParserCreate()

        def start(tag, attrs, stack=stack, parser=parser, out=out, path=path):
            if stack:
                stack[-1][3] = True
            stack.append([tag, attrs, [], False, parser.CurrentLineNumber,
                          tag in words or bool(stack and stack[-1][5])])
            if not stack[-1][5]:
                out.extend(("attr", tag, k, path, parser.CurrentLineNumber, v) for k, v in attrs.items())

        def text(data, stack=stack):
            if stack:
                stack[-1][2].append(data)

        def end(tag, stack=stack, out=out, path=path):
            tag, attrs, parts, has_child, line, in_words = stack.pop()
            if not (has_child or in_words):
                out.append(("text", tag, attrs, path, line, "".join(parts)))
        parser.StartElementHandler, parser.CharacterDataHandler, parser.EndElementHandler = start, text, end
        try:
            with open(path, "rb") as f:
                parser.ParseFile(f)
        except (OSError, xml.parsers.expat.ExpatError, ValueError):
            pass
        yield from out


def numbers_jsbsim_cannot_read(paths, value=None, empty=False, blank=False, empty_tag=None):
    """Where the XML files ``paths`` hold text meant as a number that JSBSim cannot read as one
    (:func:`_no_number`: ``nan``, ``inf``, ``0x1C``, ``5.7 7``, ``1e400``, ``<sense>one``), or, with
    ``empty``, an element with nothing in it but a unit (``<ixx unit="SLUG*FT2"/>``), or, with
    ``blank``, an attribute of blanks alone (``value=" "``), where JSBSim's own words ("Expecting a
    numeric attribute value, but got: nan", "Expected numeric value, but got no data", "but only
    got spaces") name neither the element nor the file: ``[(tag, path, line, text)]``, in the files'
    order. ``value``: the text JSBSim named, wherever an element or an attribute holds it alone (its
    XML blanks aside: a no-break space is part of it). ``empty_tag``: the elements of that name with
    nothing in them (JSBSim's "The element <gain> must either contain a value number or a property
    name"). A table's rows are read number by number."""
    want = _xml_strip(value) if value is not None else None
    found = []
    for kind, tag, a, path, line, raw in _model_texts(paths):
        t = _xml_strip(raw)
        if empty_tag is not None:
            if kind == "text" and tag == empty_tag and not t:
                found.append((tag, path, line, ""))
            continue
        if kind == "attr":                   # a value="..." JSBSim reads as a number (a property's, a test's)
            if a in NOT_NUMBER_ATTRIBUTES:
                continue
            if (want is not None and t == want and t) or (want is None and _no_number_attribute(tag, a, t)) or \
                    (blank and raw and not t):
                found.append((f'{tag} {a}="..."', path, line, raw if not t else t))
        elif tag == "tableData":             # read number by number (a stock table's "0.0," reads as 0.0)
            for m in re.finditer(r"[^ \t\n\r]+", raw):     # the row's own line
                tok = m.group(0)
                if _table_no_number(tok) and want in (None, tok):
                    found.append((tag, path, line + raw.count("\n", 0, m.start()), tok))
                    break
        elif not t:
            if empty and (set(a) == {"unit"} or not a and tag in NUMBER_TAGS):
                found.append((tag, path, line, ""))
        elif (want is None and _no_number(tag, t)) or (want is not None and t == want):
            found.append((tag, path, line, t))
    return found


# the attributes JSBSim reads of a <property> declaration: its initial value, and whether a reset keeps it
PROPERTY_ATTRIBUTES = ("value", "persistent")


def check_numbers_as_written(paths):
    """Refuse, in a model of the user's, what JSBSim reads in silence as other than it is written:
    a ``<property>`` declaration's empty ``value=""`` (read as 0), an attribute it does not read
    (``Value="1"``: the property starts at 0), and a number so small it reads as 0 (``1e-400``, in
    an element or a ``value=``), each named with its file and line."""
    for kind, tag, a, path, line, raw in _model_texts(paths):
        t = _xml_strip(raw)
        if kind == "attr" and tag == "property":
            if a not in PROPERTY_ATTRIBUTES:
                raise AircraftError(f"{path}, line {line}: <property {a}=\"{raw}\">: JSBSim reads no such attribute of a "
                                    f"<property> (it reads {', '.join(PROPERTY_ATTRIBUTES)}), so it changes nothing, as "
                                    "if it were not there; name one it reads, or leave it out")
            if a == "value" and not raw:
                raise AircraftError(f"{path}, line {line}: <property value=\"\">: an empty value, which JSBSim reads as "
                                    "0, in silence; give the property's number, or leave value out for 0")
        if (kind == "attr" and a in NOT_NUMBER_ATTRIBUTES) or (kind == "text" and tag == "tableData"):
            continue
        if _reads_as_number(t) and reads_as_zero(t):
            where = f'<{tag} {a}="{raw}">' if kind == "attr" else f"<{tag}>{t}</{tag}>"
            raise AircraftError(f"{path}, line {line}: {reads_as_zero_words(where)}")


def number_words(found):
    """:func:`numbers_jsbsim_cannot_read`'s first place, as a message says it, or ""."""
    if not found:
        return ""
    tag, path, line, text = found[0]
    more = f", and {len(found) - 1} more place{'s' if len(found) > 2 else ''}" if len(found) > 1 else ""
    if not text:
        return f"<{tag}> in {path}, line {line} holds no number{more}; give it its number"
    try:
        huge = math.isinf(float(text)) and BEGINS_AS_NUMBER.match(text) is not None and "_" not in text
    except ValueError:
        huge = False
    advice = (f"a number JSBSim reads is below the largest float, about {sys.float_info.max:.1e}" if huge else
              "a number is written in decimal, as 5.7 or 5.7e-1")
    return f"<{tag}> in {path}, line {line} holds {text!r}{more}; {advice}"


def _words_only(el):
    """Whether an element is words alone: no attribute, no element inside, and a text that is no
    number (a stock model's ``<limitation>`` or ``<note>``), which JSBSim passes over as it would a
    description."""
    if el.attrib or any(isinstance(c.tag, str) for c in el):
        return False
    text = (el.text or "").strip()
    try:
        float(text)
    except ValueError:
        return True
    return False


def _check_read(name, sec):
    """An element of ``<aerodynamics>``, ``<propulsion>`` or ``<ground_reactions>``, or of an
    ``<axis>``, that JSBSim does not read there (:data:`SECTION_READS`, :data:`AXIS_READS`) and that
    is more than words (a misspelt ``<alphalimit>``, an ``<axsi name="LIFT">``): refused, as JSBSim
    passes over it in silence."""
    from ..errors import did_you_mean

    if sec.element is None:
        return
    for c in sec.element:
        if not isinstance(c.tag, str):
            continue
        if c.tag not in SECTION_READS[name] and not _words_only(c):
            raise AircraftError(f"{sec.where}: <{name}><{c.tag}{_named(c)}>: JSBSim reads no such element there, so it "
                                f"changes nothing; {did_you_mean(c.tag, SECTION_READS[name])}it reads "
                                f"{', '.join(t for t in SECTION_READS[name] if t not in _EVERY_SECTION)}, and "
                                "<property> and <function> as every section does")
        if name == "aerodynamics" and c.tag == "axis":
            for g in c:
                if isinstance(g.tag, str) and g.tag not in AXIS_READS and not _words_only(g):
                    raise AircraftError(f"{sec.where}: <aerodynamics><axis{_named(c)}><{g.tag}{_named(g)}>: JSBSim reads "
                                        "only <function> in an axis, so it changes nothing; "
                                        f"{did_you_mean(g.tag, AXIS_READS)}make it a <function>, or leave it out")


def _check_section(name, sec):
    """A ``<metrics>`` or ``<mass_balance>`` (:class:`Section`) as JSBSim reads it: no element given
    twice, none it does not read (:data:`READ_IN`; a point mass's :data:`POINTMASS_READS` and its
    form), its locations by the names JSBSim reads, and the location it needs (the metrics' AERORP,
    the empty weight's CG)."""
    twice = _given_twice(sec.element, f"<{name}>")
    if twice:
        which = "the last" if twice[0].rsplit("<", 1)[-1].startswith("location name=") else "the first"
        raise AircraftError(f"{sec.where}: {twice[0]} is given {twice[1]} times: JSBSim reads {which} and "
                            "ignores the rest, so all but one change nothing; give it once")
    for c in sec.element:
        if not isinstance(c.tag, str):
            continue
        if c.tag not in READ_IN[name]:
            raise AircraftError(f"{sec.where}: <{name}><{c.tag}>: JSBSim reads no such element there (it reads "
                                f"{', '.join(t for t in READ_IN[name] if t not in _EVERY_SECTION)}, and <property> "
                                "and <function> as every section does), so it changes nothing; name one it reads, "
                                "or leave it out")
        if name == "mass_balance" and c.tag == "location" and c.get("name") != "CG":
            raise AircraftError(f"{sec.where}: <mass_balance><location{_named(c)}>: JSBSim reads the mass balance's "
                                "location named CG only (case counts), so it changes nothing; name it CG, or leave "
                                "it out")
        if name == "mass_balance" and c.tag == "pointmass":
            for part in c:
                if isinstance(part.tag, str) and part.tag not in POINTMASS_READS:
                    raise AircraftError(f"{sec.where}: <mass_balance><pointmass><{part.tag}>: JSBSim reads no such "
                                        f"element in a point mass (it reads {', '.join(POINTMASS_READS[:3])}), so it "
                                        "changes nothing; leave it out")
                if part.tag == "form":
                    _check_form(sec.where, part)
        if name == "metrics" and c.tag == "location" and c.get("name") not in METRICS_LOCATIONS:
            raise AircraftError(f"{sec.where}: <metrics><location{_named(c)}>: JSBSim reads the locations named "
                                f"{', '.join(METRICS_LOCATIONS)} only (case counts), so "
                                f"{'it' if _named(c) else 'one with no name'} changes nothing; name one of those, "
                                "or leave it out")
    point, what = (("AERORP", "the point the aerodynamic moments are taken about") if name == "metrics" else
                   ("CG", "where the empty weight it gives acts"))
    needed = name == "metrics" or sec.element.find("emptywt") is not None
    if needed and not any(c.tag == "location" and c.get("name") == point for c in sec.element):
        raise AircraftError(f"{sec.where}: <{name}> gives no <location name=\"{point}\">, {what} (JSBSim would take "
                            "the origin of the structural frame); give it")


def _check_tanks(tanks):
    """The tanks of the model's ``<propulsion>`` (:class:`Section`): no element given twice, and no
    negative contents (JSBSim flies them as an empty tank, in silence)."""
    for i, tank in enumerate(tanks.element.iter("tank") if tanks.element is not None else []):
        twice = _given_twice(tank, f"<propulsion><tank> {i}: ")
        if twice:
            raise AircraftError(f"{tanks.where}: {twice[0]} is given {twice[1]} times: JSBSim reads the first and "
                                "ignores the rest, so all but one change nothing; give it once")
        value = _number(tank.find("contents"))
        if value is not None and not value >= 0.0:
            raise AircraftError(f"{tanks.where}: <propulsion><tank> {i}: <contents> = {value:g}: no tank holds less "
                                "than none (JSBSim would fly it empty); give 0 or more")


# The least size of an airframe's mass and wing, as fractions of its reference length L (the larger
# of span and chord): a radius of gyration sqrt(I/m) and a wing area over span x chord. JSBSim's own
# stock models, loaded, have radii of 0.016 L (the paraglider's yaw) to 7.1 L (the mk82's pitch) and
# areas of 0.047 (J246) to 9.3 (minisgs) span x chord; a thousandth is far below every one, where a
# value is a slip of units or digits (an Iyy of 1e-9 flew nowhere and was blamed on the envelope).
LEAST_OF_REFERENCE = 1e-3
MOST_OF_REFERENCE = 1e3           # and the most: a thousand times, far above every stock model's


_TRIANGLE_WARNED = set()
_EMPTY_WEIGHT_WARNED = set()


def _mass_named(mass_kg, parts_kg, point_masses):
    """Where a mass of ``mass_kg`` comes from, as a message names it: its empty weight, its point
    masses and its fuel (``parts_kg``, in kg), the largest first, those that weigh nothing left out;
    without the parts, the point masses alone where there are any."""
    if parts_kg is None:
        return ", or in a point mass (its <weight> or <form>)" if point_masses else ""
    named = [(kg, what) for kg, what in zip(parts_kg, ("<mass_balance><emptywt>", "the point masses' <weight>",
                                                         "the tanks' <contents>")) if kg > 0.0]
    named.sort(key=lambda p: -p[0])
    form = " (or a point mass's <form>)" if point_masses else ""
    return (f", or in the {mass_kg:.3g} kg it turns on: " + ", ".join(f"{what} {kg:.3g} kg" for kg, what in named)
            + form) if named else ""


def check_loaded(found, mass_kg, inertia_kgm2, area_m2, span_m, chord_m, mass_parts_kg=None):
    """Refuse a model as JSBSim loaded it (point masses included) whose moments of inertia, wing area,
    span or chord are 0 (the element left out: JSBSim reads 0) or outside :data:`LEAST_OF_REFERENCE`
    to :data:`MOST_OF_REFERENCE` of the airframe's size, or whose inertia tensor is not positive
    definite (a product of inertia larger than the moments allow); warn, once per model and process,
    where its principal moments break the triangle inequality (no rigid body has them; some of
    JSBSim's own models do). ``found``: :func:`check_physical`'s :class:`PhysicalXml` (where each
    section is written, and what it leaves out), or the one file all are written in;
    ``inertia_kgm2`` is JSBSim's tensor J (3 x 3, the products with its signs); ``mass_parts_kg``,
    (empty weight, point masses, fuel) in kg, names what the mass a radius of gyration divides by is
    made of."""
    if isinstance(found, (str, Path)):
        found = PhysicalXml(str(found), str(found), frozenset())
    J = np.asarray(inertia_kgm2, dtype=float)
    size_m = max(span_m, chord_m)

    def left_out(tag, key, value, unit):
        where = found.metrics if tag == "metrics" else found.mass_balance
        return (f"{where}: <{tag}> gives no <{key}>, which JSBSim reads as 0"
                + (f", and its point masses add {value:.3g} {unit}" if value > 0.0 else ""))

    for key, what, value, unit in (("wingspan", "the wing's span", span_m, "m"),
                                   ("chord", "the wing's mean chord", chord_m, "m"),
                                   ("wingarea", "the wing's reference area", area_m2, "m2")):
        if not value > 0.0:
            head = left_out("metrics", key, 0.0, unit) if key in found.absent else \
                f"{found.metrics}: <metrics><{key}>: {what} is {value:g} {unit} as JSBSim loads the model"
            raise AircraftError(f"{head}, where a wing that flies has one above 0; give the model's own")
    if not LEAST_OF_REFERENCE * span_m * chord_m <= area_m2 <= MOST_OF_REFERENCE * span_m * chord_m:
        raise AircraftError(f"{found.metrics}: <metrics>: a wing area of {area_m2:.3g} m2 against a span of "
                            f"{span_m:.3g} m and a chord of {chord_m:.3g} m is {area_m2 / (span_m * chord_m):.3g} of "
                            f"span x chord, outside {LEAST_OF_REFERENCE:g} to {MOST_OF_REFERENCE:g} (JSBSim's stock "
                            "models have 0.047 to 9.3): a slip of units or digits in <wingarea>, <wingspan> or "
                            "<chord>; give the model's own")
    if found.least_radius is not None and found.least_radius[0] < LEAST_OF_REFERENCE * size_m:
        radius_m, given, shape = found.least_radius
        raise AircraftError(f"{found.mass_balance}: <mass_balance><pointmass><form shape=\"{shape}\"><radius> = {given}: "
                            f"{radius_m:.3g} m, below {LEAST_OF_REFERENCE:g} of the airframe's {size_m:.3g} m: a form "
                            "that small adds no inertia a flight could show (as one of no radius adds none), so it "
                            "changes nothing; give its size, or leave the form out")
    for i, axis in enumerate("xyz"):
        value = float(J[i, i])
        key = f"i{axis}{axis}"
        what = {"x": "roll", "y": "pitch", "z": "yaw"}[axis]
        radius_m = math.sqrt(value / mass_kg) if mass_kg > 0.0 and value > 0.0 else (0.0 if value <= 0.0 else math.inf)
        within = LEAST_OF_REFERENCE * size_m <= radius_m <= MOST_OF_REFERENCE * size_m
        if key in found.absent and not within:
            raise AircraftError(f"{left_out('mass_balance', key, value, 'kg m2')}: the {what} moment of inertia "
                                f"is {'nothing' if value <= 0.0 else f'a radius of gyration of {radius_m:.3g} m'} on a "
                                f"{size_m:.3g} m airframe, where every airframe has one of at least "
                                f"{LEAST_OF_REFERENCE:g} of its size; give the model's own")
        if not value > 0.0:
            raise AircraftError(f"{found.mass_balance}: <mass_balance><{key}>: the {what} moment of inertia is "
                                f"{value:g} kg m2 as JSBSim loads the model, point masses included, where every "
                                "airframe has one above 0; give the model's own")
        if not within:
            longer = "<wingspan>" if span_m >= chord_m else "<chord>"
            raise AircraftError(f"{found.mass_balance}: <mass_balance><{key}>: the {what} moment of inertia, "
                                f"{value:.3g} kg m2 as loaded, is a radius of gyration of {radius_m:.3g} m on "
                                f"{mass_kg:.3g} kg, {radius_m / size_m:.3g} of the airframe's {size_m:.3g} m (its "
                                f"{longer}), outside {LEAST_OF_REFERENCE:g} to {MOST_OF_REFERENCE:g} (JSBSim's stock "
                                f"models have 0.016 to 7.1 of theirs): a slip of units or digits in <{key}>, in "
                                f"<metrics>{longer}{_mass_named(mass_kg, mass_parts_kg, found.point_masses)}"
                                "; give the model's own")
    principal = np.linalg.eigvalsh(0.5 * (J + J.T))
    moments = f"Ixx, Iyy, Izz = {J[0, 0]:.4g}, {J[1, 1]:.4g}, {J[2, 2]:.4g} kg m2"
    if not principal[0] > 0.0:
        raise AircraftError(f"{found.mass_balance}: <mass_balance>: the inertia tensor as JSBSim loads the model "
                            f"({moments}; products {abs(J[0, 1]):.4g}, {abs(J[0, 2]):.4g}, {abs(J[1, 2]):.4g}) is not "
                            f"positive definite (a principal moment of {principal[0]:.4g} kg m2), which no body has: a "
                            "product of inertia (<ixy>, <ixz>, <iyz>) too large for the moments; give the model's own")
    excess = principal[2] - (principal[0] + principal[1])
    if excess > 1e-9 * principal.sum() and found.mass_balance not in _TRIANGLE_WARNED:
        _TRIANGLE_WARNED.add(found.mass_balance)
        print(f"acrc-jsb: warning: {found.mass_balance}: <mass_balance>: the principal moments of inertia as JSBSim "
              f"loads the model ({', '.join(f'{v:.4g}' for v in principal)} kg m2; {moments}) break the triangle "
              f"inequality: the largest exceeds the other two together by "
              f"{100.0 * excess / (principal[0] + principal[1]):.3g}%, which no rigid body can; flown as given (some "
              "of JSBSim's own models do so, its 787-8 by 19%)", file=sys.stderr)


def warn_no_empty_weight(found, weight_kg, empty_kg=None):
    """Once per model and process: a mass balance with no ``<emptywt>`` (JSBSim reads 0), or one of
    0 (``empty_kg``, as loaded), with the weight flown (its point masses and fuel alone)."""
    absent = "emptywt" in found.absent
    if (absent or empty_kg == 0.0) and found.mass_balance not in _EMPTY_WEIGHT_WARNED:
        _EMPTY_WEIGHT_WARNED.add(found.mass_balance)
        said = "gives no <emptywt>, which JSBSim reads as 0" if absent else "gives an <emptywt> of 0"
        print(f"acrc-jsb: warning: {found.mass_balance}: <mass_balance> {said}: "
              f"the aircraft weighs its point masses and fuel alone ({weight_kg:.4g} kg); give <emptywt> where it "
              "has an airframe of its own", file=sys.stderr)
