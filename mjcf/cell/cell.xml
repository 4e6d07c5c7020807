<!--
  Four-robot spot-welding cell of Meike et al. 2014 (Sec. III), static parts only:
  floor, lights, a car-body placeholder on its skid, and the skid fixture.
  energy_sim.cell_model.compose_cell attaches the robots (mjcf/kr210/kr210.xml)
  under prefixes r1/ .. r4/ at the base poses of the scenario.

  Estimates (no public cell drawing): the car body is a 4.5 x 1.8 x 1.2 m
  saloon-sized box pair on a 0.30 m skid, centred on the origin, x along the
  car. Every part here is drawing-only (contype = conaffinity = 0): the
  placeholder must not create contacts that would disturb the robot dynamics;
  clearances to it are not modelled.
-->
<mujoco model="cell">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <statistic center="0 0 1" extent="7"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="135" elevation="-30"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.42 0.43 0.45" rgb2="0.36 0.37 0.39"
      width="300" height="300"/>
    <material name="floor" texture="floor" texrepeat="8 8" reflectance="0.05"/>
    <material name="car_body" rgba="0.75 0.78 0.82 0.6"/>
    <material name="fixture" rgba="0.2 0.35 0.6 1"/>
  </asset>

  <default>
    <default class="static_part">
      <geom type="box" contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 6" dir="0 0 -1" directional="true"/>
    <light name="side" pos="4 -6 5" dir="-0.4 0.6 -0.7"/>
    <!-- The floor collides with the robots (they stand on it; links and tools can reach it). -->
    <geom name="floor" type="plane" size="0 0 0.05" material="floor"/>

    <body name="skid" childclass="static_part">
      <geom name="skid_rail_left" size="2.40 0.08 0.10" pos="0 0.55 0.10" material="fixture"/>
      <geom name="skid_rail_right" size="2.40 0.08 0.10" pos="0 -0.55 0.10" material="fixture"/>
      <geom name="skid_post_fl" size="0.06 0.06 0.05" pos="1.70 0.55 0.25" material="fixture"/>
      <geom name="skid_post_fr" size="0.06 0.06 0.05" pos="1.70 -0.55 0.25" material="fixture"/>
      <geom name="skid_post_rl" size="0.06 0.06 0.05" pos="-1.70 0.55 0.25" material="fixture"/>
      <geom name="skid_post_rr" size="0.06 0.06 0.05" pos="-1.70 -0.55 0.25" material="fixture"/>
    </body>

    <body name="car_body" childclass="static_part">
      <geom name="car_lower" size="2.25 0.90 0.35" pos="0 0 0.65" material="car_body"/>
      <geom name="car_cabin" size="1.20 0.75 0.25" pos="-0.20 0 1.25" material="car_body"/>
    </body>
  </worldbody>
</mujoco>
