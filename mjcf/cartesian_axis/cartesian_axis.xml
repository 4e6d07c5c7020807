<!--
  Main linear axis of the 3-DOF Cartesian robot of Carabin & Scalera (2020),
  Table 1. One slide joint "X" carries the 95 kg carriage; the servo-motor rotor
  inertia j_m is reflected through the belt-and-gear reduction K_r as joint
  armature j_m / K_r^2. Every number is derived in README.md beside this file;
  energy_sim overwrites mass and armature from the scenario at load time, so
  this file holds the Table 1 defaults.
-->
<mujoco model="cartesian_axis">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="cartesian_axis">
      <!-- armature = j_m / K_r^2 = 1.17e-2 / 0.006631455962^2 kg (README). -->
      <joint type="slide" axis="1 0 0" armature="266.0529519" damping="0" frictionloss="0"/>
      <geom contype="0" conaffinity="0" group="2"/>
      <default class="rail">
        <geom type="box" rgba="0.55 0.55 0.6 1"/>
      </default>
      <default class="carriage">
        <geom type="box" rgba="0.9 0.45 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="cartesian_axis">
      <geom class="rail" name="rail" size="0.35 0.06 0.03" pos="0.125 0 0.03" mass="0"/>
      <body name="carriage" pos="0 0 0.12">
        <!-- 95 kg load mass (Table 1); the box inertia only matters for display. -->
        <inertial pos="0 0 0" mass="95" diaginertia="0.8265 1.380667 1.979167"/>
        <joint name="X" range="-0.10 0.35"/>
        <geom class="carriage" name="carriage" size="0.20 0.15 0.06" mass="0"/>
        <site name="tcp" pos="0 0 0.06" size="0.01"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl is the motor shaft torque [N m]; gear = 1/K_r turns it into the
         carriage force [N]; ctrlrange is the 11.4 N m peak torque of Table 1. -->
    <motor name="X" joint="X" gear="150.7964474" ctrlrange="-11.4 11.4"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0"/>
  </keyframe>
</mujoco>
