<!--
  KUKA KR 210-class robot (KR 210 R2700-2 / prime kinematics), Meike et al. 2014.
  Every number is derived in README.md beside this file; derived values are
  printed by scripts/derive_kr210_params.py from ../../docs/kr210_parameters.md.

  Frames (ROS-Industrial convention, docs/kr210_parameters.md §1a): at the zero pose
  every body frame is parallel to the world, the upper arm and forearm point
  along +x, and the joint values equal KUKA's A1..A6 (A1, A4, A6 turn about -z/-x).
  Link inertials are the kroshu R2700-2 URDF values (URDF-K, CAD-derived),
  moved from kroshu's DH-style link frames into these body frames.

  Rotor inertia enters as joint armature = J_rotor*G^2; motor actuators take the
  motor shaft torque [N m] as ctrl, gear = G, force range = motor peak torque.
  No joint damping or friction: friction belongs to the drive-side model
  (Meike (7)), so that the time-scaling (beta^2) identity stays exact.

  The A2 weight balancer (Meike Fig. 2, (8)-(10)) is the spatial tendon
  "balancer" between site balancer_pivot (link_1) and balancer_crank (link_2),
  with stiffness k_sp and springlength l0 - f0/k_sp and no damping. The values
  here are the defaults of energy_sim.robot.BalancerParams; energy_sim places
  the sites and sets the spring from the scenario. The payload (body "tool" at
  attachment_site) is added by energy_sim.robot.apply_payload, not here.
-->
<mujoco model="kr210">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast"/>

  <asset>
    <material name="kuka_orange" rgba="0.96 0.47 0.0 1"/>
    <material name="kuka_grey" rgba="0.25 0.25 0.27 1"/>
    <material name="balancer" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <default>
    <default class="kr210">
      <joint damping="0" frictionloss="0"/>
      <geom type="capsule" material="kuka_orange" group="2" contype="1" conaffinity="1"/>
      <site group="4" size="0.02" rgba="0.1 0.8 0.1 1"/>
      <!-- One class per axis (each axis has its own motor/gear size):
           armature = J_rotor*G^2 [kg m^2], forcerange = ctrlrange = motor peak
           torque tau_max/(G*eta) [N m] (README "Drive train"). -->
      <default class="a1">
        <joint axis="0 0 -1" range="-3.228859116 3.228859116" armature="191.844"/>
        <motor gear="219" forcerange="-39.16196616 39.16196616" ctrlrange="-39.16196616 39.16196616"/>
      </default>
      <default class="a2">
        <joint axis="0 1 0" range="-2.443460953 -0.0872664626" armature="220.9"/>
        <motor gear="235" forcerange="-44.6057572 44.6057572" ctrlrange="-44.6057572 44.6057572"/>
      </default>
      <default class="a3">
        <joint axis="0 1 0" range="-2.094395102 2.932153143" armature="183.027"/>
        <motor gear="247" forcerange="-33.28815037 33.28815037" ctrlrange="-33.28815037 33.28815037"/>
      </default>
      <default class="a4">
        <joint axis="-1 0 0" range="-6.108652382 6.108652382" armature="32"/>
        <motor gear="200" forcerange="-14.21432494 14.21432494" ctrlrange="-14.21432494 14.21432494"/>
      </default>
      <default class="a5">
        <joint axis="0 1 0" range="-2.181661565 2.181661565" armature="31.6808"/>
        <motor gear="199" forcerange="-8.78331018 8.78331018" ctrlrange="-8.78331018 8.78331018"/>
      </default>
      <default class="a6">
        <joint axis="-1 0 0" range="-6.108652382 6.108652382" armature="9.7344"/>
        <motor gear="156" forcerange="-6.26245694 6.26245694" ctrlrange="-6.26245694 6.26245694"/>
      </default>
      <!-- Drawing-only parts: no contacts, no mass. -->
      <default class="deco">
        <geom contype="0" conaffinity="0" material="kuka_grey" mass="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="kr210">
      <inertial mass="225.96" pos="-0.0594893 0.002156 0.2032507"
        quat="0.7235335325 -0.01771753756 -0.01826574183 0.6898200337" diaginertia="12.8309 9.012 14.2959"/>
      <geom name="base" type="cylinder" size="0.42 0.11" pos="-0.05 0 0.11" material="kuka_grey"/>
      <body name="link_1" pos="0 0 0.645">
        <inertial mass="363.07" pos="0.028787176 -0.0118752494 -0.410971719"
          quat="0.8010175973 -0.5866431183 -0.1051357611 0.05627728135" diaginertia="13.2088588 31.4949853 33.8838908"/>
        <joint name="A1" class="a1"/>
        <geom name="link_1_turntable" type="cylinder" size="0.40 0.07" pos="0 0 -0.335"/>
        <geom name="link_1_column" type="box" size="0.25 0.20 0.17" pos="0.10 0 -0.10"/>
        <geom name="balancer_mount" class="deco" type="box" size="0.32 0.04 0.05" pos="-0.16 0.30 -0.067"/>
        <site name="balancer_pivot" pos="-0.4701985823 0.3 -0.06701663127"/>
        <body name="link_2" pos="0.33 0 0">
          <inertial mass="232.06" pos="0.486870982 -0.117636775 0.00190295613"
            quat="0.1084819859 0.7335808352 0.6585645811 -0.1279980842" diaginertia="57.7957098 5.63272996 58.5598456"/>
          <joint name="A2" class="a2"/>
          <geom name="link_2_hub" type="cylinder" size="0.26 0.20" pos="0 -0.12 0" quat="0.7071067812 0.7071067812 0 0"/>
          <geom name="link_2_arm" size="0.15" fromto="0 -0.12 0 1.15 -0.12 0"/>
          <geom name="link_2_a3_hub" type="cylinder" size="0.20 0.18" pos="1.15 -0.12 0" quat="0.7071067812 0.7071067812 0 0"/>
          <geom name="balancer_crank_arm" class="deco" size="0.04" fromto="0 0.3 0 -0.03603243813 0.3 0.1967273835"/>
          <site name="balancer_crank" pos="-0.03603243813 0.3 0.1967273835"/>
          <body name="link_3" pos="1.15 0 0">
            <inertial mass="190.33" pos="-0.0759625387 0.136185413 0.17377229"
              quat="0.6628516744 0.1842545294 -0.6849453632 0.2398494852" diaginertia="3.46995403 21.1713007 22.2067749"/>
            <joint name="A3" class="a3"/>
            <geom name="link_3_housing" type="box" size="0.30 0.20 0.16" pos="-0.05 0.05 0.115"/>
            <body name="link_4" pos="1.22 0 0.115">
              <inertial mass="42.41179493" pos="-1.02211125 0.0192023883 -7.57644651e-06"
                quat="2.543172396e-05 -0.06693206925 0.9977575339 3.076563479e-05" diaginertia="0.161324366 1.36451395 1.39158128"/>
              <joint name="A4" class="a4"/>
              <geom name="link_4_tube" size="0.13" fromto="-0.85 0 0 -0.32 0 0"/>
              <geom name="link_4_fork" type="box" size="0.14 0.15 0.10" pos="-0.16 0 0"/>
              <site name="wrist_centre"/>
              <body name="link_5">
                <inertial mass="16.99173213" pos="0.000303148116 -0.0657532427 0.0622355698"
                  quat="0.6395403771 -0.300430672 -0.6410961785 0.2995416619" diaginertia="0.200111909 0.120553627 0.220956495"/>
                <joint name="A5" class="a5"/>
                <geom name="link_5_hub" type="cylinder" size="0.10 0.13" quat="0.7071067812 0.7071067812 0 0"/>
                <geom name="link_5_nose" size="0.095" fromto="0 0 0 0.14 0 0"/>
                <body name="link_6" pos="0.215 0 0">
                  <inertial mass="6.6" pos="-0.2085 0 0"
                    quat="0.7071067812 0 -0.7071067812 0"
                    diaginertia="0.0114565 0.0114565 0.014535"/>
                  <joint name="A6" class="a6"/>
                  <geom name="link_6_flange" type="cylinder" size="0.10 0.02" pos="-0.02 0 0"
                    quat="0.7071067812 0 0.7071067812 0" material="kuka_grey"/>
                  <!-- KUKA $FLANGE frame: z out of the flange (URDF tool0: +90 deg about y). -->
                  <site name="attachment_site" quat="0.7071067812 0 0.7071067812 0"/>
                  <site name="tcp" quat="0.7071067812 0 0.7071067812 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Wrist parts that meet around A5 (coarse primitives of a compact wrist). -->
    <exclude name="link_3_link_5" body1="link_3" body2="link_5"/>
    <exclude name="link_4_link_6" body1="link_4" body2="link_6"/>
  </contact>

  <tendon>
    <!-- Meike (8)-(10): stiffness = k_sp [N/m], springlength = l0 - f0/k_sp [m]. -->
    <spatial name="balancer" stiffness="26400" springlength="0.0007272727273" damping="0" width="0.03" material="balancer">
      <site site="balancer_pivot"/>
      <site site="balancer_crank"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- ctrl = motor shaft torque [N m]; joint torque = gear * ctrl. -->
    <motor name="A1" joint="A1" class="a1"/>
    <motor name="A2" joint="A2" class="a2"/>
    <motor name="A3" joint="A3" class="a3"/>
    <motor name="A4" joint="A4" class="a4"/>
    <motor name="A5" joint="A5" class="a5"/>
    <motor name="A6" joint="A6" class="a6"/>
  </actuator>

  <custom>
    <!-- Axis speed limits A1..A6 [rad/s] (docs/kr210_parameters.md §1b, DS via URDF);
         energy_sim.robot.KR210_LIMITS holds the same plus a_max, j_max (GUESS). -->
    <numeric name="v_max" data="2.14675498 2.00712864 1.954768762 3.124139361 3.001966313 3.822271062"/>
  </custom>

  <keyframe>
    <!-- KUKA HOME: upper arm vertical, forearm horizontal. -->
    <key name="home" qpos="0 -1.570796327 1.570796327 0 0 0"/>
  </keyframe>
</mujoco>
