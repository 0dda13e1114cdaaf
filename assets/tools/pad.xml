<!--
Flat rubber pad for pressing and securing a workpiece, axis along flange +z.
Frame: body "body" is the Panda flange frame (panda_link8); site "tcp" is the pad centre.
Aluminium mount disc 80 mm x 20 mm (2700 kg/m^3, 0.27 kg) and a 10 mm neoprene pad
(about 1300 kg/m^3, 0.03 kg). Rubber on wood or PLA: Coulomb friction about 0.8-0.9.
-->
<mujoco model="pad">
  <compiler inertiafromgeom="true"/>
  <worldbody>
    <body name="body">
      <geom name="mount" type="cylinder" size="0.04 0.01" pos="0 0 0.01" mass="0.27" rgba="0.6 0.6 0.65 1"/>
      <geom name="rubber" type="cylinder" size="0.04 0.005" pos="0 0 0.025" mass="0.03" friction="0.85 0.005 0.0001" rgba="0.1 0.1 0.1 1"/>
      <site name="tcp" pos="0 0 0.03" size="0.002"/>
    </body>
  </worldbody>
</mujoco>
