<!--
  wiping_scene.xml : the wiping scene with the main scene: the flat plate (surface_plane.xml).
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>

  <worldbody>
    <include file="surface_plane.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
