<!--
  The FROG scene: the robot (frog.xml) on flat ground. Obstacles are added per layout by
  frog_env/scene.py (MjSpec): flat red marks in "mark" mode, or holes cut in the ground in
  "ditch" mode (the floor plane is then replaced by ground tiles over a deep pit).
-->
<mujoco model="frog_scene">
  <include file="frog.xml"/>
  <!-- timestep and integrator: the convergence check of benchmarks/timestep.py (docs/physics.md).
       The env holds each action for frame_skip = 8 steps, dt = 0.02 s. -->
  <option timestep="0.0025" integrator="Euler"/>
  <size memory="8M"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.1 0.15 0.25" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.80" rgb2="0.72 0.72 0.70"
             width="300" height="300" mark="edge" markrgb="0.6 0.6 0.6"/>
    <material name="ground" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.05"/>
    <material name="obstacle" rgba="0.85 0.1 0.1 1"/>
    <material name="pit" rgba="0.12 0.06 0.04 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0.2 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="ground" condim="3" friction="1.0 0.02 0.001"/>
  </worldbody>
</mujoco>
