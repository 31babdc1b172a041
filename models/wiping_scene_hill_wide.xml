<!--
  wiping_scene_hill_wide.xml : the main scene with a wide, low unknown hill (9 mm, sigma 4 cm; the tuning set only) (surface_hill_wide.xml)
  instead of the plane; otherwise identical to wiping_scene.xml. Main scene of the force-controlled wiping benchmark (MuJoCo 3.17.0).
  See README.md in this folder for the name contract, conventions and measured figures.
-->
<mujoco model="panda_wiping">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>
  <size memory="10M"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <default>
    <!-- nothing collides by default: the pad/surface contact is the explicit <pair>; the arm's
         links and the tool holder collide with the surface only to be caught (contype 2, see
         panda_arm.xml), and the driver stops the run on such a contact -->
    <geom contype="0" conaffinity="0"/>
  </default>

  <include file="surface_hill_wide_hfield.xml"/>
  <include file="panda_arm.xml"/>

  <worldbody>
    <light name="top" pos="0.5 0 2.0" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.6 0.6 0.6 1" contype="0" conaffinity="0"/>

    <include file="surface_hill_wide.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
