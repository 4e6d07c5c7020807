<mujoco model="kr210 scene">
  <include file="kr210.xml"/>

  <statistic center="1.2 0 1.1" extent="3.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20"/>
  </visual>

  <asset>
    <texture name="groundplane" type="2d" builtin="checker" rgb1="0.42 0.43 0.45"
      rgb2="0.36 0.37 0.39" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texrepeat="5 5" reflectance="0.05"/>
  </asset>

  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane"/>
  </worldbody>
</mujoco>
