<?xml version="1.0"?>
<!--
  Engine of the acrc-jsb blended-wing-body UAV: 13.97 kW (18.73 hp) shaft power, the paper's
  Table 1 (Shin, Min and Tahk).

  The paper's engine is a piston engine. It is modelled here with JSBSim's <electric_engine>
  (shaft power = throttle x rated power, torque = power / shaft speed), because JSBSim 1.3.3's
  <piston_engine>, scaled to a 170 cc twin two-stroke of this power (bore 50 mm, stroke 43 mm,
  2 cycles, 2 cylinders, maxrpm 7200, minmp 6 inHg), was measured to give negative shaft power at
  throttle settings up to 0.3 at 200 m and 110 km/h, and no power at all at 3000 m: its
  manifold-pressure and friction model is calibrated for aero engines of 100 hp and more.
  What this leaves out: the loss of power with altitude (about 30 % at 3000 m for a normally
  aspirated engine) and fuel consumption. The retrofit's cases use at most ~25 % of rated power,
  so the missing lapse does not limit them; see README "Aircraft model".
-->
<electric_engine name="bwb_uav_engine">
  <power unit="WATTS"> 13970.0 </power>
</electric_engine>
