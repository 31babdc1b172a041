<!--
  wiping_scene_hill_wide.xml : the wiping scene with the tuning set's wide hill (surface_hill_wide.xml and its height field); never a report case.
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>
  <include file="surface_hill_wide_hfield.xml"/>

  <worldbody>
    <include file="surface_hill_wide.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
