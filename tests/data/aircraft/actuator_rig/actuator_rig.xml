<?xml version="1.0"?>
<!-- A minimal rig for testing systems/split_surface_actuators.xml on its own, as JSBSim's own
     tests do: a 1-slug point with no aerodynamics, no engine and no ground, so that only the
     actuators move. -->
<fdm_config name="actuator_rig" version="2.0" release="BETA">
  <metrics>
    <wingarea unit="FT2">1</wingarea>
    <wingspan unit="FT">1</wingspan>
    <chord unit="FT">1</chord>
    <location name="AERORP" unit="IN"><x>0</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="IN"><x>0</x><y>0</y><z>0</z></location>
    <location name="VRP" unit="IN"><x>0</x><y>0</y><z>0</z></location>
  </metrics>
  <mass_balance>
    <ixx unit="SLUG*FT2">1</ixx>
    <iyy unit="SLUG*FT2">1</iyy>
    <izz unit="SLUG*FT2">1</izz>
    <emptywt unit="LBS">32.174</emptywt>
    <location name="CG" unit="IN"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>
  <ground_reactions/>
  <propulsion/>
  <!-- With no engine, JSBSim defines no throttle command: declare it for the throttle channel. -->
  <system name="rig_interface">
    <property value="0">fcs/throttle-cmd-norm</property>
  </system>
  <system file="split_surface_actuators"/>
  <aerodynamics/>
</fdm_config>
