<!--
  wiping_scene_dome.xml : the wiping scene with an unknown dome, a sphere of radius 0.3 m (surface_dome.xml).
  The shared parts are scene_base.xml (compiler, options, defaults, arm, light, floor) and
  scene_common.xml (contact pair, servos, sensors, keyframe); see README.md in this folder.
-->
<mujoco model="panda_wiping">
  <include file="scene_base.xml"/>

  <worldbody>
    <include file="surface_dome.xml"/>
  </worldbody>

  <include file="scene_common.xml"/>
</mujoco>
