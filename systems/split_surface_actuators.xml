<?xml version="1.0"?>
<!--
  Surface mixing and actuators for an aircraft with split elevators, split ailerons, a rudder
  channel (twin rudders move together) and one throttle.

  Shin, Min and Tahk (the paper): every control surface is u/u_c = 20/(s + 20), position limits
  +-30 deg, rate limits +-60 deg/s. JSBSim's <actuator> applies lag (Tustin), then rate limit, then
  clip; <lag>20</lag>, <rate_limit>60</rate_limit> and <clipto> +-30 on a degree-valued output give
  exactly that when the time step is set before the model loads (shared/notes/jsbsim.md). The
  command is clipped before the actuator too, so that the lag state cannot wind up beyond the stop.

  Commands keep JSBSim's standard meaning, so that JSBSim's trim and linearization see them:
    fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm, 1 = 30 deg, positive = trailing edge down
    (nose down) on both elevators;
    fcs/aileron-cmd-norm + fcs/roll-trim-cmd-norm, 1 = 30 deg, positive = roll right (left aileron
    trailing edge down, right aileron trailing edge up);
    fcs/rudder-cmd-norm + fcs/yaw-trim-cmd-norm, 1 = 30 deg, positive = trailing edge left;
    fcs/throttle-cmd-norm, through a first-order lag of 10 rad/s (servo and engine response), [0, 1],
    to fcs/throttle-actuator-pos-norm; the engine sees that times propulsion/power-available-norm
    (the altitude lapse times fault/engine-power-factor, systems/normally_aspirated_engine.xml,
    included first) in fcs/throttle-pos-norm.
  Surface positions: fcs/<surface>-pos-deg and fcs/<surface>-pos-rad, each trailing edge down
  positive (rudder: trailing edge left).
-->
<system name="split_surface_actuators">

  <!-- Fault hooks, 1 when healthy (acrc_jsb/sim/disturbances.py sets them during a fault scenario):
       the effectiveness of each elevator (the aircraft's elevator coefficients are multiplied by
       it: the surface moves, its moment is lost) and the fraction of the engine's power available
       (it scales the throttle the engine sees, after the throttle actuator). -->
  <property value="1">fault/elevator-left-effectiveness</property>
  <property value="1">fault/elevator-right-effectiveness</property>
  <property value="1">fault/engine-power-factor</property>
  <!-- the aircraft's pitch-damping coefficient Cmq is multiplied by this (a loss of pitch damping) -->
  <property value="1">fault/pitch-damping-factor</property>
  <!-- The fraction of rated power available, 1 unless an engine system computes it (the paper's UAV:
       systems/normally_aspirated_engine.xml, the altitude lapse times the fault hook). -->
  <property value="1">propulsion/power-available-norm</property>

  <channel name="Pitch">
    <summer name="fcs/elevator-sum-norm">
      <input>fcs/elevator-cmd-norm</input>
      <input>fcs/pitch-trim-cmd-norm</input>
    </summer>
    <pure_gain name="fcs/elevator-cmd-deg">
      <input>fcs/elevator-sum-norm</input>
      <gain>30.0</gain>
      <clipto><min>-30</min><max>30</max></clipto>
    </pure_gain>
    <actuator name="fcs/elevator-left-actuator">
      <input>fcs/elevator-cmd-deg</input>
      <lag>20.0</lag>
      <rate_limit>60.0</rate_limit>
      <clipto><min>-30</min><max>30</max></clipto>
      <output>fcs/elevator-left-pos-deg</output>
    </actuator>
    <actuator name="fcs/elevator-right-actuator">
      <input>fcs/elevator-cmd-deg</input>
      <lag>20.0</lag>
      <rate_limit>60.0</rate_limit>
      <clipto><min>-30</min><max>30</max></clipto>
      <output>fcs/elevator-right-pos-deg</output>
    </actuator>
    <pure_gain name="fcs/elevator-left-pos-rad">
      <input>fcs/elevator-left-pos-deg</input>
      <gain>0.017453292519943295</gain>
    </pure_gain>
    <pure_gain name="fcs/elevator-right-pos-rad">
      <input>fcs/elevator-right-pos-deg</input>
      <gain>0.017453292519943295</gain>
    </pure_gain>
  </channel>

  <channel name="Roll">
    <summer name="fcs/aileron-sum-norm">
      <input>fcs/aileron-cmd-norm</input>
      <input>fcs/roll-trim-cmd-norm</input>
    </summer>
    <pure_gain name="fcs/aileron-left-cmd-deg">
      <input>fcs/aileron-sum-norm</input>
      <gain>30.0</gain>
      <clipto><min>-30</min><max>30</max></clipto>
    </pure_gain>
    <pure_gain name="fcs/aileron-right-cmd-deg">
      <input>fcs/aileron-sum-norm</input>
      <gain>-30.0</gain>
      <clipto><min>-30</min><max>30</max></clipto>
    </pure_gain>
    <actuator name="fcs/aileron-left-actuator">
      <input>fcs/aileron-left-cmd-deg</input>
      <lag>20.0</lag>
      <rate_limit>60.0</rate_limit>
      <clipto><min>-30</min><max>30</max></clipto>
      <output>fcs/aileron-left-pos-deg</output>
    </actuator>
    <actuator name="fcs/aileron-right-actuator">
      <input>fcs/aileron-right-cmd-deg</input>
      <lag>20.0</lag>
      <rate_limit>60.0</rate_limit>
      <clipto><min>-30</min><max>30</max></clipto>
      <output>fcs/aileron-right-pos-deg</output>
    </actuator>
    <pure_gain name="fcs/aileron-left-pos-rad">
      <input>fcs/aileron-left-pos-deg</input>
      <gain>0.017453292519943295</gain>
    </pure_gain>
    <pure_gain name="fcs/aileron-right-pos-rad">
      <input>fcs/aileron-right-pos-deg</input>
      <gain>0.017453292519943295</gain>
    </pure_gain>
  </channel>

  <channel name="Yaw">
    <summer name="fcs/rudder-sum-norm">
      <input>fcs/rudder-cmd-norm</input>
      <input>fcs/yaw-trim-cmd-norm</input>
    </summer>
    <pure_gain name="fcs/rudder-cmd-deg">
      <input>fcs/rudder-sum-norm</input>
      <gain>30.0</gain>
      <clipto><min>-30</min><max>30</max></clipto>
    </pure_gain>
    <actuator name="fcs/rudder-actuator">
      <input>fcs/rudder-cmd-deg</input>
      <lag>20.0</lag>
      <rate_limit>60.0</rate_limit>
      <clipto><min>-30</min><max>30</max></clipto>
      <output>fcs/rudder-pos-deg</output>
    </actuator>
    <pure_gain name="fcs/rudder-pos-rad">
      <input>fcs/rudder-pos-deg</input>
      <gain>0.017453292519943295</gain>
    </pure_gain>
  </channel>

  <channel name="Throttle">
    <pure_gain name="fcs/throttle-clipped-norm">
      <input>fcs/throttle-cmd-norm</input>
      <gain>1.0</gain>
      <clipto><min>0</min><max>1</max></clipto>
    </pure_gain>
    <actuator name="fcs/throttle-actuator">
      <input>fcs/throttle-clipped-norm</input>
      <lag>10.0</lag>
      <clipto><min>0</min><max>1</max></clipto>
      <output>fcs/throttle-actuator-pos-norm</output>
    </actuator>
    <pure_gain name="fcs/throttle-engine-norm">
      <input>fcs/throttle-actuator-pos-norm</input>
      <gain>propulsion/power-available-norm</gain>
      <output>fcs/throttle-pos-norm</output>
    </pure_gain>
  </channel>

</system>
