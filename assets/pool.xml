<!-- Test pool of 3 x 5 x 4 m: x in [-1.5, 1.5], y in [-2.5, 2.5], z in [0, 4] (NED, surface at
     z = 0, floor at z = 4). Walls and floor are collision boxes; the surface is visual only. -->
<mujoco model="pool">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 9.82" density="0" viscosity="0"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.4 0.45" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="tiles" type="2d" builtin="checker" rgb1="0.75 0.85 0.9" rgb2="0.6 0.75 0.85"
             width="512" height="512"/>
    <material name="tiles" texture="tiles" texrepeat="4 4" reflectance="0"/>
    <material name="water" rgba="0.2 0.5 0.8 0.12"/>
  </asset>
  <include file="bluerov2_heavy.xml"/>
  <default>
    <default class="wall">
      <geom type="box" material="tiles" friction="0.6 0.005 0.0001" solref="0.02 1"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 -10" dir="0 0 1" directional="true"/>
    <geom name="floor" class="wall" pos="0 0 4.05" size="1.6 2.6 0.05"/>
    <geom name="wall_north" class="wall" pos="1.55 0 2" size="0.05 2.6 2.05"/>
    <geom name="wall_south" class="wall" pos="-1.55 0 2" size="0.05 2.6 2.05"/>
    <geom name="wall_east" class="wall" pos="0 2.55 2" size="1.5 0.05 2.05"/>
    <geom name="wall_west" class="wall" pos="0 -2.55 2" size="1.5 0.05 2.05"/>
    <geom name="surface" type="box" pos="0 0 0" size="1.5 2.5 0.001" material="water"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
