<!--
  wiping_scene_cylinder_wide.xml : the wiping scene with the tuning set's cylinder of radius 0.3 m (surface_cylinder_wide.xml); never a report case.
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>

  <worldbody>
    <include file="surface_cylinder_wide.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
