<!--
  KUKA LBR iiwa 14 R820, written for this project from the published numbers
  (kinematics, joint limits, torque and speed limits, masses, centres of mass,
  principal inertias). Primitive geoms only; no meshes.

  Sources of the numbers:
  - Kinematics (link offsets 0.1575/0.2025/0.2045/0.2155/0.1845/0.2155/0.081 m,
    flange at 0.045 m), joint ranges, torque limits (320/320/176/176/110/40/40 N m)
    and speed limits: KUKA's LBR iiwa data sheet, as also written in Drake's
    iiwa14 URDF (RobotLocomotion/drake, manipulation/models/iiwa_description/urdf/
    iiwa14_no_collision.urdf, <limit effort velocity lower upper>).
  - Masses, centres of mass and principal inertias of base and links 1-7: Drake's
    iiwa14 URDF <inertial> blocks (masses 5, 5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2 kg),
    which MuJoCo Menagerie's kuka_iiwa_14 model inherits (it is derived from Drake's
    iiwa14_spheres_dense_collision.urdf). These are not KUKA's identified values: the
    URDF's own comments list KUKA CAD masses that differ (e.g. link 5 1.69 kg, link 7
    0.31 kg). Principal inertias are written in this file's link frames (links 2, 4, 6
    carry their small inertia along the link's long axis).
  - Servo gains kp 2000, kv 200: values commonly used for this arm in MuJoCo (an
    estimate, not KUKA's); the realistic plant replaces kv by a damping ratio of 1
    (sim/rig.py).
  - Joint friction, armature, damping, delay, encoder, calibration and table errors
    are not in this file: the plant (sim/plant.py) adds them, with their sources.

  This robot-only file is the single source of truth for the arm's kinematics:
  MuJoCo loads it through dm_control's PyMJCF (sim/scene.py) and Pinocchio
  loads it with pin.buildModelFromMJCF (sim/kinematics.py).

  Pinocchio's MJCF parser reads only the first top-level body, and ignores a
  position or orientation on a joint-less root: keep "base" at the origin and
  place the robot in a scene by attachment.

  Every joint turns about its body's local z axis. Torque limits are the
  joints' actuatorfrcrange (Pinocchio reads them as effort limits); speed
  limits are in <custom> (Pinocchio does not read velocity limits from MJCF).
  actuatorgravcomp routes gravity compensation through the actuators, so it is
  counted against the torque limits as on the real arm.
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>

  <custom>
    <!-- published joint speed limits (rad/s), joints 1..7 -->
    <numeric name="joint_speed_limits" data="1.4835 1.4835 1.7453 1.3090 2.2689 2.3562 2.3562"/>
    <!-- a comfortable home pose (rad) -->
    <numeric name="home_pose" data="0 0.785 0 -1.571 0 0 0"/>
  </custom>

  <default>
    <default class="iiwa">
      <joint axis="0 0 1" actuatorgravcomp="true"/>
      <!-- the arm's geoms are visual only: just the pen tip touches the table -->
      <geom contype="0" conaffinity="0" group="2" rgba="0.95 0.45 0.05 1"/>
      <position kp="2000" kv="200"/>
      <default class="iiwa_grey">
        <geom rgba="0.6 0.6 0.62 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="iiwa" gravcomp="1">
      <inertial pos="-0.1 0 0.07" mass="5" diaginertia="0.05 0.06 0.03"/>
      <geom name="base_geom" class="iiwa_grey" type="cylinder" fromto="0 0 0 0 0 0.1575" size="0.11"/>
      <body name="link1" pos="0 0 0.1575" gravcomp="1">
        <joint name="joint1" range="-2.96706 2.96706" actuatorfrcrange="-320 320"/>
        <inertial pos="0 -0.03 0.12" mass="5.76" diaginertia="0.0333 0.033 0.0123"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.02 0 0 0.2025" size="0.075"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1" gravcomp="1">
          <joint name="joint2" range="-2.09440 2.09440" actuatorfrcrange="-320 320"/>
          <inertial pos="0.0003 0.059 0.042" mass="6.35" diaginertia="0.0305 0.011 0.0304"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 0 0 0.2045 0" size="0.075"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1" gravcomp="1">
            <joint name="joint3" range="-2.96706 2.96706" actuatorfrcrange="-176 176"/>
            <inertial pos="0 0.03 0.13" mass="3.5" diaginertia="0.025 0.0238 0.0076"/>
            <geom name="link3_geom" class="iiwa_grey" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.07"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0" gravcomp="1">
              <joint name="joint4" range="-2.09440 2.09440" actuatorfrcrange="-176 176"/>
              <inertial pos="0 0.067 0.034" mass="3.5" diaginertia="0.017 0.006 0.0164"/>
              <geom name="link4_geom" type="capsule" fromto="0 0 0 0 0.1845 0" size="0.07"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1" gravcomp="1">
                <joint name="joint5" range="-2.96706 2.96706" actuatorfrcrange="-110 110"/>
                <inertial pos="0.0001 0.021 0.076" mass="3.5" diaginertia="0.01 0.0087 0.00449"/>
                <geom name="link5_geom" class="iiwa_grey" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.062"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0" gravcomp="1">
                  <joint name="joint6" range="-2.09440 2.09440" actuatorfrcrange="-40 40"/>
                  <inertial pos="0 0.0006 0.0004" mass="1.8" diaginertia="0.0049 0.0036 0.0047"/>
                  <geom name="link6_geom" type="capsule" fromto="0 0 0 0 0.081 0" size="0.06"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1" gravcomp="1">
                    <joint name="joint7" range="-3.05433 3.05433" actuatorfrcrange="-40 40"/>
                    <inertial pos="0 0 0.02" mass="1.2" diaginertia="0.001 0.001 0.001"/>
                    <geom name="link7_geom" class="iiwa_grey" type="cylinder" fromto="0 0 0 0 0 0.045" size="0.045"/>
                    <!-- tool mounting point: z points out of the flange -->
                    <site name="flange" pos="0 0 0.045" size="0.005" rgba="0.1 0.1 0.1 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="act1" class="iiwa" joint="joint1" ctrlrange="-2.96706 2.96706"/>
    <position name="act2" class="iiwa" joint="joint2" ctrlrange="-2.09440 2.09440"/>
    <position name="act3" class="iiwa" joint="joint3" ctrlrange="-2.96706 2.96706"/>
    <position name="act4" class="iiwa" joint="joint4" ctrlrange="-2.09440 2.09440"/>
    <position name="act5" class="iiwa" joint="joint5" ctrlrange="-2.96706 2.96706"/>
    <position name="act6" class="iiwa" joint="joint6" ctrlrange="-2.09440 2.09440"/>
    <position name="act7" class="iiwa" joint="joint7" ctrlrange="-3.05433 3.05433"/>
  </actuator>
</mujoco>
