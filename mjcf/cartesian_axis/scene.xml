<mujoco model="cartesian_axis scene">
  <include file="cartesian_axis.xml"/>

  <statistic center="0.125 0 0.1" extent="0.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
