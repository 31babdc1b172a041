<!--
  wiping_scene_cylinder.xml : the wiping scene with an unknown cylinder of radius 0.2 m (surface_cylinder.xml).
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>

  <worldbody>
    <include file="surface_cylinder.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
