<!--
Work table the two arms are mounted on (like the paper's Fig. 1b). Top surface 0.75 m
above the floor, 1.3 m deep (x) by 1.6 m wide (y); the arm bases stand on its back edge.
Birch-plywood top: density about 680 kg/m^3, friction with plastics and wood about 0.5.
The table is static (welded to the world), so its mass does not enter the dynamics.
-->
<mujoco model="table">
  <worldbody>
    <body name="body" pos="0.35 0 0">
      <geom name="top" type="box" size="0.65 0.8 0.02" pos="0 0 0.73" contype="3" conaffinity="3" friction="0.5 0.005 0.0001" rgba="0.72 0.6 0.45 1"/>
      <geom name="leg_fl" type="box" size="0.03 0.03 0.355" pos="0.6 0.75 0.355" rgba="0.3 0.3 0.3 1"/>
      <geom name="leg_fr" type="box" size="0.03 0.03 0.355" pos="0.6 -0.75 0.355" rgba="0.3 0.3 0.3 1"/>
      <geom name="leg_bl" type="box" size="0.03 0.03 0.355" pos="-0.6 0.75 0.355" rgba="0.3 0.3 0.3 1"/>
      <geom name="leg_br" type="box" size="0.03 0.03 0.355" pos="-0.6 -0.75 0.355" rgba="0.3 0.3 0.3 1"/>
    </body>
  </worldbody>
</mujoco>
