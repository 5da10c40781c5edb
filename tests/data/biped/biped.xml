<mujoco model="test_biped">
  <!-- A small biped for footfall's tests: MJCF only, with classes, rotated frames and a visual-only geom. -->
  <compiler angle="radian"/>
  <default>
    <default class="leg">
      <joint axis="0 1 0" range="-1.5 1.5" damping="0.1" armature="0.01" actuatorfrcrange="-40 40"/>
      <geom type="capsule" size="0.03" density="0"/>
    </default>
  </default>
  <worldbody>
    <body name="pelvis" pos="0 0 0.5">
      <freejoint/>
      <inertial pos="0.01 0 0.05" quat="0.98 0.1 0.1 0.1" mass="4" diaginertia="0.05 0.04 0.03"/>
      <geom type="box" size="0.08 0.12 0.08" pos="0 0 0.06"/>
      <geom type="sphere" size="0.03" pos="0 0 0.2" contype="0" conaffinity="0"/>
      <body name="hip_r" pos="0 -0.08 -0.02" quat="0.70710678 0 0 0.70710678">
        <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.0008 0.0006"/>
        <joint name="hip_roll_r" class="leg" axis="0 -1 0" range="-0.5 0.5"/>
        <body name="thigh_r" quat="0.70710678 0 0 -0.70710678">
          <inertial pos="0.005 0 -0.1" quat="0.99 0.05 0.1 0" mass="1.2" diaginertia="0.01 0.009 0.002"/>
          <joint name="hip_pitch_r" class="leg"/>
          <geom class="leg" fromto="0 0 0 0 0 -0.2"/>
          <body name="shin_r" pos="0 0 -0.2">
            <inertial pos="0 0 -0.1" mass="0.8" diaginertia="0.006 0.006 0.001"/>
            <joint name="knee_r" class="leg" range="-2.0 0.1"/>
            <geom class="leg" fromto="0 0 0 0 0 -0.2"/>
            <body name="foot_r" pos="0 0 -0.2">
              <inertial pos="0.02 0 -0.04" mass="0.3" diaginertia="0.0006 0.0005 0.0002"/>
              <joint name="ankle_r" class="leg" range="-1.0 1.0"/>
              <geom type="box" size="0.07 0.04 0.01" pos="0.02 0 -0.05"/>
            </body>
          </body>
        </body>
      </body>
      <body name="hip_l" pos="0 0.08 -0.02" quat="0.70710678 0 0 0.70710678">
        <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.0008 0.0006"/>
        <joint name="hip_roll_l" class="leg" axis="0 -1 0" range="-0.5 0.5"/>
        <body name="thigh_l" quat="0.70710678 0 0 -0.70710678">
          <inertial pos="0.005 0 -0.1" quat="0.99 0.05 0.1 0" mass="1.2" diaginertia="0.01 0.009 0.002"/>
          <joint name="hip_pitch_l" class="leg"/>
          <geom class="leg" fromto="0 0 0 0 0 -0.2"/>
          <body name="shin_l" pos="0 0 -0.2">
            <inertial pos="0 0 -0.1" mass="0.8" diaginertia="0.006 0.006 0.001"/>
            <joint name="knee_l" class="leg" range="-2.0 0.1"/>
            <geom class="leg" fromto="0 0 0 0 0 -0.2"/>
            <body name="foot_l" pos="0 0 -0.2">
              <inertial pos="0.02 0 -0.04" mass="0.3" diaginertia="0.0006 0.0005 0.0002"/>
              <joint name="ankle_l" class="leg" range="-1.0 1.0"/>
              <geom type="box" size="0.07 0.04 0.01" pos="0.02 0 -0.05"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="knee_r" kp="10"/>
  </actuator>
</mujoco>
