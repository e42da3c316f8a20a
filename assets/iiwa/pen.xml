<!--
  A pen tool for the iiwa flange, with a compliant tip.

  The pen body's frame is the flange frame once attached (z out of the
  flange). The refill ("tip" body) slides along z on a spring: 1000 N/m,
  damping 10 N s/m, 10 mm travel, 2 mm preload, 20 g moving mass
  (lighter refills made the contact chatter with MuJoCo's default contact softness) (the spring pushes the refill
  against its outer stop with 2 N). Pressing the tip into the table pushes the
  refill in and keeps the contact force smooth, which a rigid pen cannot.

  Sites:
    tip_nominal  in the rigid pen body, where the tip ends with the refill
                 fully out; this is the "pen tip" frame for kinematics and IK
                 (z along the pen axis, pointing out of the tip).
    tip          on the sliding refill, the actual writing point.
  Only the tip geom collides (with the table top).
-->
<mujoco model="pen">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="pen">
      <geom contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.18 1"/>
    </default>
  </default>
  <worldbody>
    <body name="pen" childclass="pen" gravcomp="1">
      <inertial pos="0 0 0.05" mass="0.08" diaginertia="1.2e-4 1.2e-4 2e-5"/>
      <geom name="mount" type="cylinder" fromto="0 0 0 0 0 0.012" size="0.035"/>
      <geom name="barrel" type="cylinder" fromto="0 0 0.012 0 0 0.130" size="0.008" rgba="0.1 0.3 0.8 1"/>
      <!-- where the virtual hand of simulated kinesthetic teaching holds the pen -->
      <site name="grip" pos="0 0 0.080" size="0.004" rgba="0.9 0.7 0.6 1"/>
      <site name="tip_nominal" pos="0 0 0.146" size="0.001" rgba="1 0 0 1"/>
      <body name="refill" pos="0 0 0.130" gravcomp="1">
        <joint name="tip_slide" type="slide" axis="0 0 1" range="-0.010 0"
               stiffness="1000" springref="0.002" damping="10"/>
        <inertial pos="0 0 0.005" mass="0.02" diaginertia="4e-7 4e-7 4e-8"/>
        <geom name="refill" type="cylinder" fromto="0 0 -0.010 0 0 0.014" size="0.003" rgba="0.9 0.9 0.9 1"/>
        <geom name="tip" type="sphere" pos="0 0 0.015" size="0.001" rgba="0.05 0.05 0.05 1"
              contype="1" conaffinity="1" condim="3" friction="0.2 0.005 0.0001"/>
        <site name="tip" pos="0 0 0.016" size="0.001" rgba="1 0 0 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
