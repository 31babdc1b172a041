<!--
  wiping_scene_bump.xml : the wiping scene with a smooth hill the controller does not know (surface_bump.xml and its height field).
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>
  <include file="surface_bump_hfield.xml"/>

  <worldbody>
    <include file="surface_bump.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
