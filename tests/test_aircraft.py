"""The UAV model: generated file up to date, full-envelope tables, trim envelope, linear modes."""
import importlib.util
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from acrc_jsb.control import design as D
from acrc_jsb.errors import AircraftError, TrimError
from acrc_jsb.sim.jsbsim_adapter import AIRCRAFT_DIR, Simulator

XML = AIRCRAFT_DIR / "bwb_uav" / "bwb_uav.xml"


def load_generator():
    spec = importlib.util.spec_from_file_location("make_bwb_uav", AIRCRAFT_DIR / "bwb_uav" / "make_bwb_uav.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_xml_is_what_the_generator_writes():
    assert XML.read_text() == load_generator().model_xml(), "run aircraft/bwb_uav/make_bwb_uav.py"


def test_alpha_tables_cover_plus_minus_180_and_beta_tables_90():
    root = ET.parse(XML).getroot()
    alpha_rows, beta_rows = [], []
    for table in root.iter("table"):
        var = table.find("independentVar").text.strip()
        xs = [float(line.split()[0]) for line in table.find("tableData").text.strip().splitlines()]
        (alpha_rows if var == "aero/alpha-rad" else beta_rows if var == "aero/beta-rad" else []).append(xs)
    assert len(alpha_rows) >= 3 and len(beta_rows) >= 4
    for xs in alpha_rows:
        assert xs[0] == pytest.approx(-np.pi, abs=1e-3) and xs[-1] == pytest.approx(np.pi, abs=1e-3)
    for xs in beta_rows:
        assert xs[0] == pytest.approx(-np.pi / 2, abs=1e-3) and xs[-1] == pytest.approx(np.pi / 2, abs=1e-3)


def test_lift_curve_has_a_stall_and_a_flat_plate_region():
    gen = load_generator()
    a = np.radians(np.arange(-180, 181, 0.5))
    cl = gen.lift_coefficient(a)
    cd = gen.drag_coefficient(a)
    k = np.argmax(cl)
    assert 12 < np.degrees(a[k]) < 20 and 0.9 < cl[k] < 1.3          # CLmax and stall angle
    at90 = np.argmin(np.abs(a - np.pi / 2))
    assert abs(cl[at90]) < 0.05 and cd[at90] == pytest.approx(gen.CD_P + gen.CD_MAX, rel=0.02)
    assert cd.min() > 0


@pytest.mark.parametrize("alt,v,alpha_range,thr_range", [
    (200, 120, (1, 6), (0.1, 0.4)),
    (1000, 100, (4, 9), (0.1, 0.4)),
    (3000, 95, (7, 12), (0.1, 0.4)),
])
def test_trims_at_the_paper_points(alt, v, alpha_range, thr_range):
    tp = Simulator().trim(alt, v)
    d = tp.as_dict()
    assert alpha_range[0] < d["alpha_deg"] < alpha_range[1]
    assert thr_range[0] < d["throttle_norm"] < thr_range[1]
    assert abs(d["elevator_deg"]) < 15
    assert d["altitude_m"] == pytest.approx(alt, abs=0.1)
    assert d["airspeed_kmh"] == pytest.approx(v, abs=0.1)


@pytest.mark.parametrize("alt", [0, 1750, 3500])
@pytest.mark.parametrize("v", [90, 115, 140])
def test_trims_over_the_envelope(alt, v):
    tp = Simulator().trim(alt, v)
    assert 0 < tp.throttle_norm < 1 and abs(tp.elevator_norm) < 0.5


def test_trim_fails_clearly_below_stall_speed():
    with pytest.raises(TrimError, match=r"bwb_uav.xml: trim at altitude_m = 200, airspeed_kmh = 60: .*flight envelope"):
        Simulator().trim(200, 60)


def test_unknown_aircraft_names_the_folder_and_the_choices():
    with pytest.raises(AircraftError, match=r"aircraft = 'no_such_plane': not found in .*the repository has: bwb_uav"):
        Simulator("no_such_plane")


def test_unknown_property_is_an_error_not_a_new_property():
    from acrc_jsb.sim.properties import Prop

    sim = Simulator()
    with pytest.raises(AircraftError, match="fcs/elevatr-cmd-norm"):
        sim.set(Prop("fcs/elevatr-cmd-norm", "norm", "norm", 1.0, "a typo"), 0.1)
    assert not sim._pm.hasNode("fcs/elevatr-cmd-norm")


def test_linearized_modes_are_stable_with_short_period_and_phugoid(design):
    A = design.airframe.A
    lon = [D.AIRFRAME_STATES.index(s) for s in ("Vt", "Alpha", "Theta", "Q")]
    ev = np.linalg.eigvals(A[np.ix_(lon, lon)])
    osc = sorted([z for z in ev if z.imag > 0], key=abs)
    assert len(osc) == 2, ev
    phugoid, short = osc
    assert all(z.real < 0 for z in ev)
    wn_ph, z_ph = abs(phugoid), -phugoid.real / abs(phugoid)
    wn_sp, z_sp = abs(short), -short.real / abs(short)
    assert 0.1 < wn_ph < 1.0 and 0.0 < z_ph < 0.6          # slow, lightly damped
    assert 3.0 < wn_sp < 15.0 and 0.3 < z_sp < 0.9         # fast, well damped
    lat = [D.AIRFRAME_STATES.index(s) for s in ("Beta", "Phi", "P", "R")]
    ev_lat = np.linalg.eigvals(A[np.ix_(lat, lat)])
    assert np.sum(np.abs(ev_lat.imag) > 1) == 2            # a Dutch roll pair
    assert np.all(ev_lat.real < 0.01)


def test_jsbsims_linearization_restores_the_time_step():
    sim = Simulator()
    sim.trim(200, 120)
    sim.linearize_jsbsim()
    t0 = sim.time_s
    sim.step()
    assert sim.time_s - t0 == pytest.approx(0.01)
