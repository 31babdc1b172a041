<!--
  scene_base.xml : what every wiping scene shares before its surface: the compiler, the
  physics options (1 kHz, implicitfast, elliptic friction cones), the offscreen size, the
  default that nothing collides (the pad/surface contact is scene_common.xml's explicit
  <pair>; the arm's collision geoms meet the surface only to be caught, see panda_arm.xml, and
  the driver stops the run on such a contact), the arm, the light and the floor.
  Included first by every wiping_scene*.xml; see README.md in this folder for the name
  contract, conventions and measured figures.
-->
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>
  <size memory="10M"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <include file="panda_arm.xml"/>

  <worldbody>
    <light name="top" pos="0.5 0 2.0" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.6 0.6 0.6 1" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
