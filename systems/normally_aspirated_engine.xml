<?xml version="1.0"?>
<!--
  What JSBSim's <electric_engine> leaves out of the paper's piston engine: the loss of power with
  altitude and the fuel it burns. Included by the aircraft before split_surface_actuators, whose
  throttle channel multiplies the throttle the engine sees by propulsion/power-available-norm.
  The rated power is the engine file's own <power> alone: acrc-jsb reports the power available as
  that times power-available-norm (acrc_jsb/sim/airframe.py, rated_power_w), so an edited engine
  has no second number here to disagree with.

  Power lapse of a normally aspirated piston engine, Gagg and Farrar (1934), as given by
  Gudmundsson, "General Aviation Aircraft Design" (2014), section 7.2:
      P / P_SL = sigma - (1 - sigma) / 7.55,     sigma = rho / rho_SL (atmosphere/sigma)
  1.0 at sea level, 0.97 at 200 m, 0.71 at 3000 m. With the electric engine's shaft power =
  throttle x rated power, scaling the throttle by this factor scales the power available by it.

  Fuel: burned at a stated brake specific fuel consumption from tank 0, so that the mass falls in
  flight. The BSFC is derived from the paper's Table 1: 40 min of endurance on the 2.0 kg of fuel
  (maximum take-off 55 kg less 50 kg empty less 3 kg payload, aircraft/bwb_uav/make_bwb_uav.py) at
  the nominal cruise's 2.79 kW of shaft power (200 m, 120 km/h, acrc-jsb trim) gives
  2.0 / (2.79 x 40/60) = 1.075 kg/kWh = 1.77 lb/(hp h) = 4.91e-4 lb/(hp s); a small carburetted
  two-stroke lies near that. The drain is a rate times simulation/dt, which is zero while JSBSim
  trims, so trimming burns nothing.
-->
<system name="normally_aspirated_engine">

  <!-- brake specific fuel consumption, lb/(hp s), derived above from Table 1 -->
  <property value="4.91e-4">propulsion/bsfc-lb_hp_s</property>

  <channel name="Engine power lapse">
    <fcs_function name="propulsion/power-lapse-norm">
      <description>Gagg and Farrar: sigma - (1 - sigma)/7.55, the fraction of sea-level power</description>
      <function>
        <difference>
          <property>atmosphere/sigma</property>
          <quotient>
            <difference><value>1.0</value><property>atmosphere/sigma</property></difference>
            <value>7.55</value>
          </quotient>
        </difference>
      </function>
      <clipto><min>0</min><max>1</max></clipto>
    </fcs_function>
    <fcs_function name="propulsion/power-available-norm">
      <description>fraction of rated power available: the lapse times the fault hook</description>
      <function>
        <product>
          <property>propulsion/power-lapse-norm</property>
          <property>fault/engine-power-factor</property>
        </product>
      </function>
    </fcs_function>
  </channel>

  <channel name="Fuel">
    <!-- JSBSim's FGElectric leaves its shaft power (power-hp) uninitialised until the engine's first
         step, and the flight control system runs before the propulsion: the first drain, in run_ic,
         reads whatever the memory held. At dt = 0 a finite value burns nothing, but a NaN or an
         infinity made the tank empty (2 kg lighter, another trim) in about one load in 2000. Here
         anything that is not a number from 0 to 1e6 hp burns nothing. -->
    <fcs_function name="propulsion/shaft-power-burning-hp">
      <description>the shaft power the fuel flow is computed from: 0 where power-hp is no power</description>
      <function>
        <ifthen>
          <and>
            <ge><property>propulsion/engine/power-hp</property><value>0.0</value></ge>
            <le><property>propulsion/engine/power-hp</property><value>1.0e6</value></le>
          </and>
          <property>propulsion/engine/power-hp</property>
          <value>0.0</value>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="propulsion/fuel-flow-lbs_sec">
      <description>BSFC times shaft power</description>
      <function>
        <product>
          <property>propulsion/bsfc-lb_hp_s</property>
          <property>propulsion/shaft-power-burning-hp</property>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="propulsion/fuel-drain">
      <description>tank 0 less this step's fuel, never below empty</description>
      <function>
        <max>
          <value>0.0</value>
          <difference>
            <property>propulsion/tank[0]/contents-lbs</property>
            <product>
              <property>propulsion/fuel-flow-lbs_sec</property>
              <property>simulation/dt</property>
            </product>
          </difference>
        </max>
      </function>
      <output>propulsion/tank[0]/contents-lbs</output>
    </fcs_function>
  </channel>

</system>
