<!--
  bimanual_scene.xml : two arms of the same robot file. The wiping arm is scene_base.xml's
  (panda_arm.xml at the origin, names as every wiping scene's); the holding arm is
  panda_arm.xml again, attached with the prefix "holder_" on a base 1.1 m along x facing the
  wiping arm (its joints holder_joint1..7, motors holder_motor1..7, its own tool and pad,
  which carry nothing here). The board is a free body welded to the holding arm's tool
  (equality `board_grip`: 11.5 cm along the tool axis, i.e. 2.5 cm beyond its pad's face, the
  board's frame turned 180 degrees about the tool axis so that it starts with the world's
  axes), with the names of the wiping contract: body `surface`, geom `surface_geom`, site
  `surface_frame` on its top face. It has no rig: the holding arm moves it.

  Home: the wiping arm as in every scene; the holding arm palm up under the board, whose top
  face is at the wiping scenes' P = (0.55, 0, 0.55) (IK; every joint at least 0.54 rad from
  its limit, manipulability 0.10). The board (1 kg, a 30 x 30 x 2 cm plate) has no gravity
  compensation: the holding arm carries it. The weld's solref 0.002 (twice the 1 kHz
  timestep, the stiffest MuJoCo allows): a 5 N push moves the board about 0.02 mm in its grip.
  The arms' collision geoms meet the board (contype 2 against its conaffinity 2), not each
  other, as in every scene.
-->
<mujoco model="panda_bimanual">
  <include file="scene_base.xml"/>

  <asset>
    <model name="holder_arm" file="panda_arm.xml"/>
  </asset>

  <worldbody>
    <body name="holder_base" pos="1.1 0 0" quat="0 0 0 1">
      <attach model="holder_arm" body="link0" prefix="holder_"/>
    </body>
    <body name="surface" pos="0.55 0 0.55">
      <freejoint name="board_free"/>
      <inertial pos="0 0 -0.01" mass="1.0" diaginertia="0.0075 0.0075 0.015"/>
      <geom name="surface_geom" type="box" size="0.15 0.15 0.01" pos="0 0 -0.01"
            contype="0" conaffinity="2" density="0" rgba="0.55 0.7 0.55 1"/>
      <!-- z = outward normal, x = world x at home, y = world y -->
      <site name="surface_frame" pos="0 0 0" quat="1 0 0 0" size="0.01" rgba="0 0 1 1" group="2"/>
    </body>
  </worldbody>

  <equality>
    <weld name="board_grip" body1="holder_tool" body2="surface" relpose="0 0 0.115 0 0 0 1"
          solref="0.002 1"/>
  </equality>

  <include file="scene_contact.xml"/>

  <keyframe>
    <!-- qpos = joint1..7, pad_slide, holder_joint1..7, holder_pad_slide, board_free (xyz,
         quat: the weld's pose at the holder's home, which the driver sets again on reset);
         ctrl = motor1..7 (gravity torques, as every scene's home), holder_motor1..7 (about
         its gravity torques with the board; the driver commands them every tick) -->
    <key name="home"
         qpos="0 0.0569 0 -1.3248 0 1.3817 0  0
               1.273135 1.222011 -1.407629 -2.114337 -1.796832 1.258029 0.776685  0
               0.550011 0 0.55 -1 0 -0.00021 0"
         ctrl="0 -27.375 0.055 18.666 0.684 1.953 0
               0 -26.5 -29.3 6.699 -0.566 -2.851 0"/>
  </keyframe>
</mujoco>
