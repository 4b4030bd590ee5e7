<!--
  FROG (Four-legged Robot for Optimal Gaits), after Wu, Shao & Wang: a 55 kg quadruped with one
  hip pitch and one knee pitch joint per leg. Dimensions: trunk 1.15 m x 0.70 m, hips at
  x = +-0.45 m, y = +-0.30 m from the trunk centre, thigh + shank = 0.75 m, standing height
  about 0.95 m (trunk centre 0.71 m at the 0.9 rad stance knee, camera head on top). Frames and sign conventions:
  frog_env/constants.py. The actuators are PD servos computed by MuJoCo at every physics step:
      torque = clip(kp * (ctrl - q) - kv * qdot, -tau_max, tau_max)
  A feed-forward torque tau_ff is passed as ctrl = q_target + tau_ff / kp (see frog_env/control.py),
  so the single torque limit of each geared DC motor applies to PD + feed-forward together.
  This file is the robot alone; scene.xml adds the ground, lights and the obstacles' materials.
-->
<mujoco model="frog">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="frog">
      <geom contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1"/>
      <!-- armature 0.15 kg m^2: reflected rotor inertia of a geared DC motor (e.g. 1.5e-5 kg m^2
           at 100:1); no frictionloss (dry joint friction): its 8 constraint rows cost 9% of
           mj_step for a torque under 0.3% of the limit. See docs/physics.md. -->
      <joint damping="1.0" armature="0.15"/>
      <default class="hip">
        <joint axis="0 -1 0" range="-1.0 1.5"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-0.05 2.2"/>
      </default>
      <default class="thigh">
        <geom type="capsule" fromto="0 0 0 0 0 -0.375" size="0.04" mass="1.8" rgba="0.3 0.3 0.35 1"/>
      </default>
      <default class="shank">
        <geom type="capsule" fromto="0 0 0 0 0 -0.345" size="0.028" mass="0.9" rgba="0.55 0.55 0.6 1"/>
      </default>
      <!-- solref "0.02 2": the foot contact is overdamped (damping ratio 2, MuJoCo's default is
           1), as a rubber foot pad is, instead of springing back. With the default the four
           stiff legs chattered on the ground (a foot's load jumping 0-500 N from one control
           step to the next) and each unloaded instant let a stance foot hop towards its
           command: most zone touches were such slides. The foot's priority makes its solref
           the contact's. Measured in docs/paper-mapping.md (session 14).
           friction 1.5 (high-grip rubber; was 1.0, session 15) made fewer slides and falls.
           Under MuJoCo's default pyramidal friction cone it also softens the normal contact
           (standing sinkage 0.3 -> 1.0 cm); harder friction without that (elliptic cone,
           impratio 100) did not help, so the softer pad is likely part of the gain. -->
      <default class="foot">
        <geom type="sphere" pos="0 0 -0.375" size="0.03" mass="0.05" contype="1" conaffinity="1"
              condim="3" solref="0.02 2" friction="1.5 0.02 0.001" priority="1"
              rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="foot_site">
        <site type="sphere" pos="0 0 -0.375" size="0.034" rgba="0 0 0 0"/>
      </default>
      <default class="pd_hip">
        <general gaintype="fixed" biastype="affine" gainprm="800" biasprm="0 -800 -20"
                 forcerange="-120 120"/>
      </default>
      <default class="pd_knee">
        <general gaintype="fixed" biastype="affine" gainprm="800" biasprm="0 -800 -20"
                 forcerange="-120 120"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.757" childclass="frog">
      <freejoint name="root"/>
      <geom name="trunk_geom" type="box" size="0.575 0.35 0.08" mass="43" contype="1" conaffinity="1"
            rgba="0.85 0.55 0.15 1"/>
      <geom name="head_geom" type="box" pos="0.45 0 0.185" size="0.06 0.12 0.06" mass="1.0" rgba="0.2 0.2 0.25 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <camera name="head" pos="0.5 0 0.225" xyaxes="0 -1 0 0.643 0 0.766" fovy="59.4"/>
      <camera name="track" mode="trackcom" pos="-1.2 -3.2 1.6" xyaxes="0.94 -0.34 0 0.12 0.33 0.94" fovy="50"/>
      <body name="LF_thigh" pos="0.45 0.3 0">
        <joint name="LF_hip" class="hip"/>
        <geom name="LF_thigh_geom" class="thigh"/>
        <body name="LF_shank" pos="0 0 -0.375">
          <joint name="LF_knee" class="knee"/>
          <geom name="LF_shank_geom" class="shank"/>
          <geom name="LF_foot" class="foot"/>
          <site name="LF_foot_site" class="foot_site"/>
        </body>
      </body>
      <body name="RF_thigh" pos="0.45 -0.3 0">
        <joint name="RF_hip" class="hip"/>
        <geom name="RF_thigh_geom" class="thigh"/>
        <body name="RF_shank" pos="0 0 -0.375">
          <joint name="RF_knee" class="knee"/>
          <geom name="RF_shank_geom" class="shank"/>
          <geom name="RF_foot" class="foot"/>
          <site name="RF_foot_site" class="foot_site"/>
        </body>
      </body>
      <body name="LH_thigh" pos="-0.45 0.3 0">
        <joint name="LH_hip" class="hip"/>
        <geom name="LH_thigh_geom" class="thigh"/>
        <body name="LH_shank" pos="0 0 -0.375">
          <joint name="LH_knee" class="knee"/>
          <geom name="LH_shank_geom" class="shank"/>
          <geom name="LH_foot" class="foot"/>
          <site name="LH_foot_site" class="foot_site"/>
        </body>
      </body>
      <body name="RH_thigh" pos="-0.45 -0.3 0">
        <joint name="RH_hip" class="hip"/>
        <geom name="RH_thigh_geom" class="thigh"/>
        <body name="RH_shank" pos="0 0 -0.375">
          <joint name="RH_knee" class="knee"/>
          <geom name="RH_shank_geom" class="shank"/>
          <geom name="RH_foot" class="foot"/>
          <site name="RH_foot_site" class="foot_site"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="LF_hip" joint="LF_hip" class="pd_hip"/>
    <general name="LF_knee" joint="LF_knee" class="pd_knee"/>
    <general name="RF_hip" joint="RF_hip" class="pd_hip"/>
    <general name="RF_knee" joint="RF_knee" class="pd_knee"/>
    <general name="LH_hip" joint="LH_hip" class="pd_hip"/>
    <general name="LH_knee" joint="LH_knee" class="pd_knee"/>
    <general name="RH_hip" joint="RH_hip" class="pd_hip"/>
    <general name="RH_knee" joint="RH_knee" class="pd_knee"/>
  </actuator>

  <sensor>
    <touch name="LF_touch" site="LF_foot_site"/>
    <touch name="RF_touch" site="RF_foot_site"/>
    <touch name="LH_touch" site="LH_foot_site"/>
    <touch name="RH_touch" site="RH_foot_site"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
