<!--
  A table with a drawing sheet. The table model's origin is the floor point
  below the table's centre. Site "drawing_frame" is the drawing frame: origin
  at the centre of the drawing area on the table surface, z up, x and y along
  the table's edges. Only the top collides.
-->
<mujoco model="table">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="table">
      <geom contype="0" conaffinity="0" group="2" rgba="0.55 0.40 0.25 1"/>
    </default>
  </default>
  <worldbody>
    <body name="table" childclass="table">
      <geom name="top" type="box" pos="0 0 0.88" size="0.30 0.45 0.02"
            contype="1" conaffinity="1" condim="3" friction="0.2 0.005 0.0001" group="1"/>
      <geom name="sheet" type="box" pos="0 0 0.9001" size="0.148 0.21 0.0001" rgba="0.97 0.97 0.95 1"/>
      <geom name="leg1" type="cylinder" fromto=" 0.27  0.42 0  0.27  0.42 0.86" size="0.02"/>
      <geom name="leg2" type="cylinder" fromto="-0.27  0.42 0 -0.27  0.42 0.86" size="0.02"/>
      <geom name="leg3" type="cylinder" fromto=" 0.27 -0.42 0  0.27 -0.42 0.86" size="0.02"/>
      <geom name="leg4" type="cylinder" fromto="-0.27 -0.42 0 -0.27 -0.42 0.86" size="0.02"/>
      <site name="drawing_frame" pos="0 0 0.90" size="0.005" rgba="0 0.6 0 1"/>
    </body>
  </worldbody>
</mujoco>
