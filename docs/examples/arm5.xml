<!-- arm5 (docs/examples/arm5.py): a planar 5-link arm of arm3's and arm4's reach
     (0.20 + 0.17 + 0.15 + 0.13 + 0.10 = 0.75 m), a torque motor on each hinge (|ctrl| <= 3),
     "ee" at the tip of the last link, "hand" on it. The shared scene's classes apply. -->
<mujoco model="arm5">
  <worldbody>
    <body name="link1">
      <joint name="shoulder" class="link" damping="0.5"/>
      <geom name="link1" class="link" fromto="0 0 0 0.2 0 0" mass="0.2"/>
      <body name="link2" pos="0.2 0 0">
        <joint name="elbow" class="link" range="-2.6 2.6" damping="0.3"/>
        <geom name="link2" class="link" fromto="0 0 0 0.17 0 0" mass="0.15"/>
        <body name="link3" pos="0.17 0 0">
          <joint name="wrist1" class="link" range="-2.6 2.6" damping="0.2"/>
          <geom name="link3" class="link" fromto="0 0 0 0.15 0 0" mass="0.11"/>
          <body name="link4" pos="0.15 0 0">
            <joint name="wrist2" class="link" range="-2.2 2.2" damping="0.15"/>
            <geom name="link4" class="link" fromto="0 0 0 0.13 0 0" mass="0.08"/>
            <body name="link5" pos="0.13 0 0">
              <joint name="wrist3" class="link" range="-2.0 2.0" damping="0.1"/>
              <geom name="link5" class="link" fromto="0 0 0 0.1 0 0" mass="0.05"/>
              <site name="ee" pos="0.1 0 0" size="0.01" rgba="1 1 0 1"/>
              <site name="hand" pos="0.03 0 0" size="0.005" rgba="1 1 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder" gear="1" ctrlrange="-3 3"/>
    <motor name="elbow" joint="elbow" gear="0.6" ctrlrange="-3 3"/>
    <motor name="wrist1" joint="wrist1" gear="0.4" ctrlrange="-3 3"/>
    <motor name="wrist2" joint="wrist2" gear="0.3" ctrlrange="-3 3"/>
    <motor name="wrist3" joint="wrist3" gear="0.2" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
