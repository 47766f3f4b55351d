"""The scenario reference, ``docs/scenarios.md``, generated from the declared schemas.

Every key table in it is :func:`acrc_jsb.schema.markdown` of the table the loader validates
against (:mod:`acrc_jsb.studies.scenario`, :mod:`acrc_jsb.sim.disturbances`,
:mod:`acrc_jsb.control.element`, :mod:`acrc_jsb.studies.suite`, the baseline's
:class:`~acrc_jsb.control.baseline.BaselineGains`), and the worked example is loaded while the
text is made, so the document cannot drift from the code: ``tests/test_docs.py`` compares the file
with :func:`scenario_reference`. Regenerate it with::

    python -m acrc_jsb.studies.reference > docs/scenarios.md
"""
from __future__ import annotations

from .. import schema as S

REGENERATE = "python -m acrc_jsb.studies.reference > docs/scenarios.md"

# The worked example: a complete scenario file (tests/test_docs.py loads it and flies it).
EXAMPLE = '''\
# climb_and_turn: at 2000 m and 110 km/h, a 30 m climb at 10 s, then a 20 deg turn at 30 s.
#
# Verifies: a step away from the design point (bwb_uav's: 200 m, 120 km/h) flies as intended.
name = "climb_and_turn"
description = "2000 m / 110 km/h: +30 m at 10 s, heading +20 deg at 30 s, 60 s"
aircraft = "bwb_uav"
duration_s = 60.0

[rates]
sim_hz = 100                # JSBSim's rate
control_hz = 100            # the controllers' rate: sim_hz divided by a whole number

# No [design_point]: the baseline is designed at the airframe profile's (bwb_uav: 200 m, 120 km/h).

[initial]                   # trimmed here at t = 0; the commands start here
altitude_m = 2000.0         # or: altitude_above_design_m = 1800.0 (relative to the design point)
speed_kmh = 110.0           # or: speed_factor_of_design = 0.916666666666667
heading_deg = 0.0

[[commands]]                # from t = 10 s: 30 m above the initial altitude, 2030 m
time_s = 10.0
altitude_change_m = 30.0    # or: altitude_m = 2030.0

[[commands]]                # from t = 30 s: heading 20 deg; altitude (2030 m) and speed unchanged
time_s = 30.0
heading_change_deg = 20.0   # or: heading_deg = 20.0

[controllers]
run = ["baseline", "acrc", "nn"]
'''

# A suite of two shipped scenarios (tests/test_docs.py loads it).
SUITE_EXAMPLE = '''\
name = "mine"
description = "case 2 calm and in turbulence, and the altitude steps calm"
seeds = [1, 2]
turbulence = { severity = 4, windspeed_20ft_mps = 15.0 }

[[scenarios]]
scenario = "case2"                      # a name in scenarios/, or a path to a .toml file
part = "held_out"

[[scenarios]]
scenario = "suite_altitude_steps"
part = "tuning"
variants = ["calm"]
duration_s = 60.0                       # fly only the first 60 s
'''

def _leaves(table):
    """The table without its sub-tables (documented under headings of their own)."""
    return S.Table(fields={k: f for k, f in table.fields.items() if not isinstance(f, S.Table)}, doc=table.doc)


def _fmt(x):
    if isinstance(x, bool):
        return "true" if x else "false"
    return format(x, "g") if isinstance(x, float) else str(x)


def _toml_inline(d):
    parts = []
    for k, v in d.items():
        if isinstance(v, list):
            v = "[" + ", ".join(_fmt(x) if not isinstance(x, list) else "[" + ", ".join(map(_fmt, x)) + "]"
                                for x in v) + "]"
        elif isinstance(v, str):
            v = f'"{v}"'
        else:
            v = _fmt(v)
        parts.append(f"{k} = {v}")
    return ", ".join(parts)


def _example_steps():
    """The worked example loaded, and its command steps resolved (a table of absolute values)."""
    import tomllib

    from . import scenario

    sc = scenario.from_document(tomllib.loads(EXAMPLE), "example.toml")
    h, v, psi = sc.initial.altitude_m, sc.initial.speed_kmh, sc.initial.heading_deg
    lines = ["| from t | altitude command | airspeed command | heading command |", "| --- | --- | --- | --- |",
             f"| 0 s (the initial condition) | {h:g} m | {v:g} km/h | {psi:g} deg |"]
    for c in sc.commands:
        h = c.altitude_m if c.altitude_m is not None else h
        v = c.speed_kmh if c.speed_kmh is not None else v
        psi = c.heading_deg if c.heading_deg is not None else psi
        lines.append(f"| {c.time_s:g} s | {h:g} m | {v:g} km/h | {psi:g} deg |")
    return sc, "\n".join(lines) + "\n"


def scenario_reference():
    """The full Markdown text of docs/scenarios.md."""
    from ..control import element as EL
    from ..control.baseline import GAIN_LIMIT, GAIN_SCHEMA
    from ..sim import airframe as AF
    from ..sim import disturbances as D
    from . import scenario as SC
    from . import suite as SU

    uav = AF.find("bwb_uav")
    dp = uav.profile["design_point"]
    env = uav.profile["envelope"]
    _, steps = _example_steps()
    at_design = f"{_fmt(dp['altitude_m'])} m and {_fmt(dp['speed_kmh'])} km/h"
    envelope = (f"{_fmt(env['altitude_m'][0])}-{_fmt(env['altitude_m'][1])} m, "
                f"{_fmt(env['speed_kmh'][0])}-{_fmt(env['speed_kmh'][1])} km/h")
    warn = f"{SC.WARN_ALTITUDE_CHANGE_M:g} m or {SC.WARN_SPEED_CHANGE_KMH:g} km/h"
    out = []
    w = out.append

    w(f"""# Scenario reference

<!-- Generated from the declared schemas by `{REGENERATE}`; do not edit by hand
(tests/test_docs.py fails when this file and the code disagree). -->

A **scenario** is one TOML file that says what is flown: the aircraft, for how long, where its
baseline autopilot is designed (the *design point*), where the flight starts (the *initial
condition*, trimmed there at t = 0), a schedule of *commands* (altitude, airspeed, heading), the
*controllers* that fly it (each flies the same scenario from the same trim, one after the other),
and optionally *disturbances* and *faults*. The shipped ones are in `scenarios/*.toml`; any file
anywhere works:

```sh
acrc-jsb run --scenario path/to/file.toml                 # by path
acrc-jsb run --scenario nominal                           # by name: scenarios/nominal.toml
acrc-jsb run --scenario path/to/file.toml --controllers baseline --duration-s 20 --no-plots
acrc-jsb list                                             # the shipped scenarios, each one checked
```

The output goes to `runs/NAME/<UTC time>/` (`NAME` is the scenario's `name`, by default the
file's). Every key, type, unit, range and default is checked before anything flies; a problem is
one line on stderr, `file: field = value: what is allowed`, and exit status 2. A number is taken
to a billionth of its range (1e-7 m/s on a 0-100 m/s noise): a value other than 0 finer than that
acts as nothing and is refused. Sections below: what is relative to what, a worked example, the
reference of every key, and suites.

## Design point, initial condition, commands: what is relative to what

* The **design point** (`[design_point]`; by default the airframe profile's, for `bwb_uav`
  {at_design}) is where the baseline autopilot is designed: its gains, its trim
  feed-forward and the adaptive elements' linear model all belong to it, whatever is flown.
* The **initial condition** (`[initial]`, required) is where the aircraft is trimmed at t = 0, and
  where every command starts: before the first step the commands are the initial altitude,
  airspeed and heading.
* **Commands** (`[[commands]]`, any number of steps): from `time_s` on, the named commands take the
  given values and hold them until a later step changes them (piecewise constant); a step names
  only what changes.

Each flight value can be given absolutely or relative to one of these points:

| table | absolute key | relative key | relative to |
| --- | --- | --- | --- |
| `[initial]` | `altitude_m` | `altitude_above_design_m` (+800: 800 m above) | the design point's altitude |
| `[initial]` | `speed_kmh` | `speed_factor_of_design` (0.9: 90 %) | the design point's airspeed |
| `[[commands]]` | `altitude_m` | `altitude_change_m` (+30: 30 m above) | the **initial** altitude |
| `[[commands]]` | `speed_kmh` | `speed_factor_of_initial` (1.1: 110 %) | the **initial** airspeed |
| `[[commands]]` | `heading_deg` | `heading_change_deg` (+20: 20 deg to the right) | the **initial** heading |

* Give the absolute key or the relative one, never both. `[initial]` needs an altitude and an
  airspeed in one form or the other; its heading is 0 unless given.
* A relative command is relative to the initial condition, **not to the previous step**: two steps
  of `altitude_change_m = 30` are one climb of 30 m, not two, and `altitude_change_m = 0` returns
  to the initial altitude.
* Why relative keys: a case written relative to the design point (`case1`: 800 m above it at
  0.83 of its speed) flies on any airframe (`--aircraft c172x`), where the absolute values of one
  airframe may lie outside another's envelope.
* Checks on the resolved values: an initial condition outside the airframe's envelope (`bwb_uav`:
  {envelope}) is an error. A command outside it is flown with a warning on
  stderr (the run will end as `diverged` when the aircraft leaves the envelope), and so is a
  command more than {warn} from the initial condition (most often an absolute
  value written where a change was meant).
* Steps come in order: `time_s` must not decrease from one step to the next, and no step (and no
  fault) may come after `duration_s`.
""")
    renamed = [f"`[{t}]` `{old}`: use {new}" if t == "initial" else f"`[[{t}]]` `{old}`: use {new}"
               for t, table in SC.RENAMED.items() for old, new in table.items()]
    w("\nKeys of earlier versions are refused with what replaced them (the old relative keys were\n"
      "relative to the design point even in commands):\n\n" + "".join(f"* {r}\n" for r in renamed))

    w(f"""
## Worked example

Start at 2000 m and 110 km/h (away from `bwb_uav`'s design point, {at_design}, where
the baseline stays designed), climb 30 m at t = 10 s, turn 20 deg at t = 30 s, and fly 60 s with
the baseline and both retrofits. Save it as `climb_and_turn.toml` and run
`acrc-jsb run --scenario climb_and_turn.toml`:

```toml
{EXAMPLE.rstrip()}
```

What its commands resolve to (the loader's values, the table generated by loading the file above):

{steps}
To add a step, append another `[[commands]]` table; for example a 5 % deceleration at 45 s, with
altitude and heading held where the earlier steps left them:

```toml
[[commands]]
time_s = 45.0
speed_factor_of_initial = 0.95    # 0.95 x 110 km/h = 104.5 km/h
```

To add a disturbance or a fault, add `[disturbances]` or `[[faults]]` (below), e.g.
`[[faults]]` `time_s = 20.0`, `kind = "elevator_effectiveness"`, `factor = 0.5`.

## Key reference

Every table below is generated from the declaration the loader checks the file against. The
default column is what an absent key means; "-" is an optional key without a default (its
meaning says what then holds), "required" one that must be given.

### Top level

The keys before the first `[table]`.

""")
    w(S.markdown(_leaves(SC.TOP), "top level"))
    w("""
### `[rates]`, `[design_point]`, `[initial]`

""")
    w(S.markdown(SC.TOP.fields["rates"], "[rates]") + "\n")
    w(S.markdown(SC.TOP.fields["design_point"], "[design_point]") + "\n")
    w(S.markdown(SC.TOP.fields["initial"], "[initial]"))
    w("""
Give `altitude_m` or `altitude_above_design_m`, and `speed_kmh` or `speed_factor_of_design`.

### `[[commands]]`

Each `[[commands]]` table is one step; every key but `time_s` is optional (what is not named keeps
its value).

""")
    w(S.markdown(SC.COMMAND, "[[commands]]"))

    acrc, nn = EL.element_class("acrc"), EL.element_class("nn")
    retro = uav.profile.get("retrofit", {})
    generic = AF.DEFAULTS["retrofit"]
    w("""
### `[controllers]`

`run` names the controllers flown (the command line's `--controllers` replaces it); a table per
controller holds its settings: `[controllers.baseline.gains]`, `[controllers.acrc]`,
`[controllers.nn]`, or `[controllers."module:Class"]` for an element brought from outside the
package (README, "Bring your own element"). A table for a controller that is neither flown nor
built in is refused; the built-in elements' tables are checked even when they are not flown.

""")
    w(S.markdown(SC.CONTROLLERS_TABLE, "[controllers]"))
    prof_design = uav.profile.get("baseline", {}).get("design", "fixed")
    w(f"""
#### The baseline: `[controllers.baseline.gains]`

Any of the baseline autopilot's gains (`acrc_jsb/control/baseline.py`, `BaselineGains`), the
others keeping theirs. The defaults below are the hand design for the paper's UAV, used where the
airframe profile says `design = "fixed"` (`bwb_uav`: `{prof_design}`); with `design = "auto"` (the
default for other airframes) the gains are designed at the design point and the profile's
`[baseline.gains]`, then these, are laid over them, each checked against the declaration below
(`GAIN_SCHEMA`): a loop gain may have either sign (an automatic design may flip one where another
airframe's convention is the opposite) and at most {GAIN_LIMIT:g} in size (beyond it the loop
saturates its command at a thousandth of a unit of error); time constants and limits are positive.

""")
    w(S.markdown(GAIN_SCHEMA, "[controllers.baseline.gains]"))
    w(f"""
#### The adaptive elements: `[controllers.acrc]`, `[controllers.nn]`

An element's table holds its own keys and the keys of the retrofit machinery around it (the same
for every element). Each key's value is the scenario's, else the airframe profile's
(`[retrofit.NAME]`), else the default below; `acrc-jsb evaluate --set NAME.KEY=VALUE` lays a value
over all three. Where the profile sets a key, what is flown is therefore not the defaults column:

| airframe | `[retrofit.acrc]` | `[retrofit.nn]` |
| --- | --- | --- |
| `bwb_uav` (`aircraft/bwb_uav/profile.toml`) | `{_toml_inline(retro.get("acrc", {}))}` | `{_toml_inline(retro.get("nn", {}))}` |
| any other without a profile of its own | `{_toml_inline(generic.get("acrc", {}))}` | `{_toml_inline(generic.get("nn", {}))}` |

`acrc`: {acrc.description}; its own keys:

""")
    w(S.markdown(S.Table(fields=acrc.SETTINGS), "[controllers.acrc]") + "\n")
    w(f"`nn`: {nn.description}; its own keys:\n\n")
    w(S.markdown(S.Table(fields=nn.SETTINGS), "[controllers.nn]") + "\n")
    w("Refused where they would do nothing: " + "; ".join(f"`{k}` where {why}" for k, (_, why) in
                                                      nn.ACTS_ONLY_IF.items()) + ".\n\n")
    w("The retrofit machinery's keys, accepted in `[controllers.acrc]`, `[controllers.nn]` and the table\n"
      "of any other element:\n\n")
    w(S.markdown(S.Table(fields=EL.RETROFIT_SETTINGS), "[controllers.acrc] and [controllers.nn]: the machinery"))

    w("""
### `[disturbances]`

Each is optional and set once at the start (the gust at its `time_s`). A sub-table may be written
either way: `[disturbances.wind]` with one key a line, or inline in `[disturbances]`, e.g.
`wind = { north_mps = 0.0, east_mps = -8.0 }`. The timeseries log the true state, not the noisy
measurements.

""")
    subs = [f"{S.markdown(f, f'[disturbances.{k}]')}" for k, f in D.DISTURBANCES.fields.items()]
    w("\n".join(subs))
    w("""
### `[[faults]]`

Each `[[faults]]` table is one fault, acting from its `time_s` to the end; `kind` (required)
says which, and the other keys are those of its kind. Faults act through properties the airframe
must have (`bwb_uav` has them all; README, "Disturbances, faults and robust adaptation").

""")
    w(f"| key | type and allowed values | unit | default | meaning |\n| --- | --- | --- | --- | --- |\n"
      f"| `kind` | one of {', '.join(f'`{k}`' for k in D.FAULTS)} | - | required | which fault |\n\n")
    w("\n".join(S.markdown(t, f'[[faults]] kind = "{k}"') for k, t in D.FAULTS.items()))

    w("""
## Suites

A **suite** (`scenarios/suites/NAME.toml`, or any path) lists scenarios for `acrc-jsb evaluate
--suite NAME|PATH`, which flies each calm and in turbulence (its `variants`), the turbulent variant
once per seed, with every controller, and judges where a retrofit helps and where it does harm.
`part` splits it for `acrc-jsb tune`: the tuning sees only the `tuning` scenarios, the `held_out`
ones judge it. The tuning chooses each element's learning rates, size, `intervals`, `inputs` and
`k_obs`, so a `tuning` scenario may not set those in its own `[controllers.acrc]` or
`[controllers.nn]` (`tune` refuses it, naming the key); its other settings are flown as written. A
scenario given as a relative path ending in `.toml` is found beside the suite file. For example:

```toml
""" + SUITE_EXAMPLE.rstrip() + """
```

""")
    w(S.markdown(_leaves(SU.SUITE), "suite: top level") + "\n")
    w(S.markdown(SU.SUITE.fields["turbulence"], "suite: [turbulence]") + "\n")
    w(S.markdown(SU.ENTRY, "[[scenarios]]"))
    w("\nThe turbulent variant flies the suite's `turbulence` in place of the scenario's own, once with\n"
      "each of the suite's `seeds`.\n")
    return "".join(out)


if __name__ == "__main__":
    import sys

    sys.stdout.write(scenario_reference())
