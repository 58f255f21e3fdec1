<!--
  AMOS II on a heightfield terrain. The simulation (thesislib/simulation.py) loads this file once and,
  per run, sets the floor's friction, solref, solimp and the heightfield data from the terrain's five
  features (mapping table: README.md). The values here are those of flat concrete.
  Physics: dt 0.01 s, implicitfast integrator (chosen by measurement, see README.md).
-->
<mujoco model="amos2 scene">
  <include file="amos2.xml"/>

  <option timestep="0.01" integrator="implicitfast" cone="pyramidal"/>
  <size memory="4M"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <asset>
    <!-- 4 m x 4 m, 5 cm cells; elevation 0.16 m is the largest amplitude (data scales within it) -->
    <hfield name="terrain" nrow="81" ncol="81" size="2 2 0.16 0.05"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.45 0.42 0.38" rgb2="0.55 0.52 0.48" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="hfield" hfield="terrain" material="grid" contype="1" conaffinity="2"
          priority="1" friction="1.1 0.005 0.0001" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"
          condim="3"/>
  </worldbody>
</mujoco>
