<!--
  BlueROV2 Heavy (Blue Robotics), body frame FRD (x forward, y starboard, z down), origin at
  the centre of gravity. Meant to be included into a scene whose world frame is NED (gravity
  along +z). Mass and inertia are overwritten from auv_gym.params at load time; the geoms here
  are visual (group 1) except one collision box with the Heavy's outer dimensions
  (457 x 575 x 254 mm). Thruster geoms sit at auv_gym.thrusters.THRUSTER_POSITIONS, their axes
  along the thrust directions.
-->
<mujoco model="bluerov2_heavy">
  <default>
    <default class="rov_visual">
      <geom contype="0" conaffinity="0" group="1" mass="0" density="0"/>
    </default>
    <default class="rov_thruster">
      <geom type="cylinder" size="0.045 0.035" material="thruster" contype="0" conaffinity="0"
            group="1" mass="0" density="0"/>
    </default>
  </default>

  <asset>
    <material name="acrylic" rgba="0.75 0.85 0.95 0.45"/>
    <material name="aluminium" rgba="0.6 0.6 0.62 1"/>
    <material name="hdpe" rgba="0.08 0.08 0.09 1"/>
    <material name="foam" rgba="0.1 0.3 0.75 1"/>
    <material name="thruster" rgba="0.15 0.15 0.16 1"/>
    <material name="tether" rgba="0.95 0.75 0.1 1"/>
  </asset>

  <worldbody>
    <body name="rov" pos="0 0 0">
      <inertial pos="0 0 0" mass="11.4" diaginertia="0.26 0.23 0.245"/>
      <!-- contact geometry -->
      <geom name="rov_hull" type="box" size="0.2285 0.2875 0.127" group="3" rgba="1 0 0 0.1"
            friction="0.5 0.005 0.0001" mass="0" density="0"/>
      <!-- electronics enclosure (4" acrylic tube) with aluminium end caps -->
      <geom class="rov_visual" type="cylinder" size="0.0575 0.15" zaxis="1 0 0" pos="0.02 0 -0.02"
            material="acrylic"/>
      <geom class="rov_visual" type="cylinder" size="0.06 0.01" zaxis="1 0 0" pos="0.175 0 -0.02"
            material="aluminium"/>
      <geom class="rov_visual" type="cylinder" size="0.06 0.01" zaxis="1 0 0" pos="-0.135 0 -0.02"
            material="aluminium"/>
      <!-- battery tube -->
      <geom class="rov_visual" type="cylinder" size="0.035 0.13" zaxis="1 0 0" pos="0 0 0.085"
            material="aluminium"/>
      <!-- HDPE side panels and cross members -->
      <geom class="rov_visual" type="box" size="0.2285 0.006 0.11" pos="0 0.17 0" material="hdpe"/>
      <geom class="rov_visual" type="box" size="0.2285 0.006 0.11" pos="0 -0.17 0" material="hdpe"/>
      <geom class="rov_visual" type="box" size="0.015 0.17 0.006" pos="0.2 0 0.11" material="hdpe"/>
      <geom class="rov_visual" type="box" size="0.015 0.17 0.006" pos="-0.2 0 0.11" material="hdpe"/>
      <!-- buoyancy foam on top (negative z is up) -->
      <geom class="rov_visual" type="box" size="0.2285 0.1 0.035" pos="0 0.06 -0.14" material="foam"/>
      <geom class="rov_visual" type="box" size="0.2285 0.1 0.035" pos="0 -0.06 -0.14" material="foam"/>
      <geom class="rov_visual" type="box" size="0.06 0.06 0.035" pos="0 0.23 -0.14" material="foam"/>
      <geom class="rov_visual" type="box" size="0.06 0.06 0.035" pos="0 -0.23 -0.14" material="foam"/>
      <!-- 8 x T200: 4 vectored horizontal, 4 vertical (Heavy configuration) -->
      <geom name="thruster1" class="rov_thruster" pos="0.156 0.111 0.085" zaxis="0.7071 -0.7071 0"/>
      <geom name="thruster2" class="rov_thruster" pos="0.156 -0.111 0.085" zaxis="0.7071 0.7071 0"/>
      <geom name="thruster3" class="rov_thruster" pos="-0.156 0.111 0.085" zaxis="-0.7071 -0.7071 0"/>
      <geom name="thruster4" class="rov_thruster" pos="-0.156 -0.111 0.085" zaxis="-0.7071 0.7071 0"/>
      <geom name="thruster5" class="rov_thruster" pos="0.12 0.218 0" zaxis="0 0 -1"/>
      <geom name="thruster6" class="rov_thruster" pos="0.12 -0.218 0" zaxis="0 0 1"/>
      <geom name="thruster7" class="rov_thruster" pos="-0.12 0.218 0" zaxis="0 0 1"/>
      <geom name="thruster8" class="rov_thruster" pos="-0.12 -0.218 0" zaxis="0 0 -1"/>
      <!-- nose marker so the heading is visible in renders -->
      <geom class="rov_visual" type="sphere" size="0.02" pos="0.235 0 -0.02" rgba="1 0.4 0 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <site name="tether_attach" pos="-0.2 0 -0.05" size="0.01" rgba="0.95 0.75 0.1 1"/>
    </body>
  </worldbody>

  <sensor>
    <accelerometer name="accelerometer" site="imu"/>
    <gyro name="gyro" site="imu"/>
    <velocimeter name="velocimeter" site="imu"/>
    <framepos name="position" objtype="site" objname="imu"/>
    <framequat name="orientation" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
