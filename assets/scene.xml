<!-- Shared scene for every robot x task model: physics options, rendering quality, default
     classes for robot links and task objects, the floor, a light and two top-down cameras.
     The arms move in the horizontal plane z = 0 (hinge axes along z, no gravity). -->
<mujoco model="scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" gravity="0 0 0" integrator="Euler"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="512" offheight="512"/>
  </visual>
  <default>
    <default class="link">
      <geom type="capsule" size="0.02" contype="1" conaffinity="0" condim="1"
            solref="0.04 1" rgba="0.3 0.5 0.9 1"/>
      <joint type="hinge" axis="0 0 1" armature="0.01"/>
    </default>
    <default class="pulley">
      <geom type="cylinder" size="0.02 0.01" contype="0" conaffinity="0" mass="0.001" group="3"
            rgba="0.9 0.9 0.2 1"/>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="1" condim="1" solref="0.04 1" rgba="1 1 1 1"/>
    </default>
    <default class="wall">
      <geom type="box" contype="0" conaffinity="1" condim="1" solref="0.04 1"
            rgba="0.45 0.45 0.45 1"/>
    </default>
    <default class="marker">
      <geom contype="0" conaffinity="0" rgba="1 0.1 0.1 1"/>
      <site rgba="1 0.1 0.1 1" size="0.01"/>
    </default>
  </default>
  <worldbody>
    <light name="top" pos="0.3 0 2" dir="0 0 -1" directional="true"/>
    <camera name="top" pos="0.3 0 1.55" xyaxes="0 -1 0 1 0 0" fovy="45"/>
    <!-- the image experiment's camera (paper 5.4), the same for every robot: straight down,
         the base at the bottom, +x up; at z = 0 it sees the square x -0.239...0.699,
         y -0.444...0.494 (1.75 tan 15 deg = 0.469 m either side), which holds the base, both
         arms' home poses and their scripted blockpush and reach episodes, and every
         condition's block and goal, with about 2 cm to spare (tests/envs/test_render.py) -->
    <camera name="workspace" pos="0.23 0.025 1.75" xyaxes="0 -1 0 1 0 0" fovy="30"/>
    <!-- a plane's third size is only the spacing of the grid it is drawn with: at 0.01 it was
         240 x 240 quads, which tripled the time of every CPU-rendered frame
         (benchmarks/render.py); it never collides (contype = conaffinity = 0) -->
    <geom name="floor" type="plane" pos="0 0 -0.04" size="1.2 1.2 0.1" contype="0"
          conaffinity="0" rgba="0.15 0.18 0.2 1"/>
    <geom name="base" type="cylinder" pos="0 0 -0.01" size="0.04 0.02" contype="0"
          conaffinity="0" rgba="0.2 0.2 0.2 1"/>
  </worldbody>
</mujoco>
