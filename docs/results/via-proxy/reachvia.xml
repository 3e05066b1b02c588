<!-- reachvia (an experiment's proxy task, not one of the product's): bring the end effector to
     the red target after passing a via point beside and beyond it, placed as pull.xml places
     its via point relative to the block (local (0.1, -0.1)). No object, nothing to collide
     with. -->
<mujoco model="reachvia">
  <worldbody>
    <body name="task_anchor">
      <geom name="target" class="marker" type="sphere" size="0.025"/>
      <site name="target" class="marker"/>
      <site name="via" class="marker" pos="0.1 -0.1 0" rgba="1 0.6 0.6 0"/>
    </body>
  </worldbody>
</mujoco>
