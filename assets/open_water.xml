<!-- Open water: no walls, world frame NED (x north, y east, z down), gravity along +z.
     Hydrodynamics are applied by auv_gym.plant (MuJoCo's fluid model is switched off). -->
<mujoco model="open_water">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.05" integrator="RK4" gravity="0 0 9.82" density="0" viscosity="0"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.4 0.45" diffuse="0.6 0.6 0.6"/>
    <rgba haze="0.05 0.25 0.35 1"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.1 0.3 0.4" rgb2="0.12 0.35 0.45"
             width="512" height="512"/>
    <material name="seabed" texture="grid" texrepeat="10 10" reflectance="0"/>
  </asset>
  <include file="bluerov2_heavy.xml"/>
  <worldbody>
    <light name="sun" pos="0 0 -10" dir="0 0 1" directional="true"/>
    <!-- a visual seabed 6 m down, for orientation only (no contacts) -->
    <geom name="seabed" type="plane" size="20 20 0.1" pos="0 0 6" zaxis="0 0 -1"
          material="seabed" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
