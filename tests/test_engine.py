"""The engine: a normally aspirated piston engine's loss of power with altitude and its fuel burn
(systems/normally_aspirated_engine.xml around JSBSim's electric engine)."""
import re
from pathlib import Path

import pytest

from acrc_jsb.sim import properties as P
from acrc_jsb.sim.jsbsim_adapter import Simulator

ROOT = Path(__file__).resolve().parents[1]


def full_throttle_power_w(altitude_m, sim=None):
    """Shaft power with the throttle at its stop, propeller spun up, at this altitude; and the
    power available the harness reports there."""
    sim = sim or Simulator()
    sim.trim(altitude_m, 110.0)
    sim.move_trim_to_commands()
    sim.set_throttle(1.0)
    for _ in range(100):
        sim.step()
    return sim.get(P.ENGINE_POWER), sim.power_available_w()


def test_full_throttle_power_at_3000_m_is_that_of_a_normally_aspirated_engine():
    sea, sea_avail = full_throttle_power_w(0.0)
    high, high_avail = full_throttle_power_w(3000.0)
    assert 0.62 <= high / sea <= 0.78                        # Gagg and Farrar: 0.71
    assert sea == pytest.approx(13970.0, rel=1e-3)            # the paper's Table 1 at sea level
    assert high == pytest.approx(high_avail, rel=1e-3) and sea == pytest.approx(sea_avail, rel=1e-3)  # it climbs a little


def test_fuel_is_burned_and_the_mass_falls_in_flight():
    sim = Simulator()
    sim.trim(200.0, 120.0)
    sim.move_trim_to_commands()
    m0, f0 = sim.get(P.MASS), sim.get(P.FUEL)
    for _ in range(1000):            # 10 s at the nominal cruise
        sim.step()
    burned = f0 - sim.get(P.FUEL)
    # BSFC 1.075 kg/kWh at about 2.8 kW: 8.4 g in 10 s
    assert burned == pytest.approx(1.075 * sim.get(P.ENGINE_POWER) / 1000 * 10 / 3600, rel=0.03)
    assert m0 - sim.get(P.MASS) == pytest.approx(burned, rel=1e-6)


def test_trimming_burns_no_fuel():
    sim = Simulator()
    sim.trim(200.0, 120.0)
    f0 = sim.get(P.FUEL)
    sim.trim(1000.0, 100.0)
    assert sim.get(P.FUEL) == pytest.approx(f0, abs=2e-3)   # only the 1 s spin-up flies


def test_the_power_available_reported_is_the_edited_engine_files(tmp_path):
    """The report took its rated power from a constant in systems/normally_aspirated_engine.xml: an
    engine file edited to 9 kW still reported 13.5 kW at 200 m."""
    import shutil

    from acrc_jsb.sim import airframe as AF

    shutil.copytree(AF.REPO_AIRCRAFT, tmp_path / "ac")
    engine = tmp_path / "ac" / "bwb_uav" / "Engines" / "bwb_uav_engine.xml"
    engine.write_text(re.sub(r'<power unit="WATTS">\s*[\d.]+', '<power unit="WATTS"> 9000.0', engine.read_text()))
    shaft, reported = full_throttle_power_w(200.0, Simulator("bwb_uav", tmp_path / "ac"))
    assert shaft == pytest.approx(9000.0 * 0.97, rel=0.01)                   # the engine flies its file
    assert reported == pytest.approx(shaft, rel=1e-3)                        # and the report says so


@pytest.mark.parametrize("garbage", [float("nan"), float("inf"), -1e300])
def test_the_fuel_survives_a_shaft_power_that_is_no_number_before_the_first_step(garbage):
    """JSBSim's FGElectric leaves power-hp uninitialised until its first step, and the fuel drain
    (systems/normally_aspirated_engine.xml) runs before it in run_ic: a NaN there once emptied the
    tank (2 kg lighter, another trim), about one model load in 2000, measured. It burns nothing now."""
    import jsbsim

    from acrc_jsb.sim import airframe as AF

    af = AF.find("bwb_uav")
    fdm = jsbsim.FGFDMExec(str(af.root))
    fdm.set_dt(0.01)
    fdm.set_aircraft_path(str(af.aircraft_dir))
    fdm.load_model("bwb_uav")
    full = fdm["propulsion/tank[0]/contents-lbs"]
    fdm["propulsion/engine/power-hp"] = garbage        # what the uninitialised member may hold
    fdm["ic/h-sl-ft"] = 656.0
    fdm["ic/vt-kts"] = 65.0
    fdm.run_ic()
    assert fdm["propulsion/tank[0]/contents-lbs"] == full == pytest.approx(4.409)
