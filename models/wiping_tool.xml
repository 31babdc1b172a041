<!--
  wiping_tool.xml : wiping tool with a compliant pad, bolted to the Panda flange.
  Included inside body link7 of panda_arm.xml. Tool axis = link7 z = tool z (points from the
  flange toward the work surface).

  Mass budget (everything below site wrist_ft): tool body 0.25 kg + pad 0.05 kg = 0.30 kg.
  Geometry along the tool axis (tool frame, origin = flange interface):
     z = 0 .. 0.07   holder (cylinder r = 0.025)
     z = 0.07 .. 0.09 pad at rest (cylinder r = 0.03, 2 cm thick; pad body origin at z = 0.08)
     z = 0.09         nominal contact face = site tcp
  Pad compliance: slide joint pad_slide along the tool axis (+z = extension out of the holder,
  compression is negative), stiffness 2000 N/m, springref 0 = qpos0 = mid travel,
  range +-15 mm (20 N compresses 10 mm, leaving 5 mm margin before the end stop),
  damping 10 Ns/m (pad alone: wn = 200 rad/s, zeta = 0.5). Gravity sag of the pad
  (0.05 kg * 9.81 / 2000) = 0.25 mm.
-->
<mujoco>
  <body name="tool" pos="0 0 0.107">
    <!-- holder: 0.25 kg solid cylinder r 0.025, length 0.07 (+ a bit of plate), COM z = 0.035 -->
    <inertial pos="0 0 0.035" mass="0.25" diaginertia="1.41e-4 1.41e-4 7.8e-5"/>
    <site name="wrist_ft" pos="0 0 0" quat="1 0 0 0" size="0.01" rgba="1 0 0 1" group="2"/>
    <geom class="visual_dark" type="cylinder" size="0.04 0.004" pos="0 0 0.004"/>
    <geom class="collision" type="cylinder" size="0.04 0.004" pos="0 0 0.004"/>
    <geom class="visual" type="cylinder" size="0.025 0.035" pos="0 0 0.035" rgba="0.3 0.5 0.8 1"/>
    <geom name="tool_holder" class="collision" type="cylinder" size="0.025 0.035" pos="0 0 0.035"/>
    <!-- tcp: pad contact face at rest, z out of the pad -->
    <site name="tcp" pos="0 0 0.09" quat="1 0 0 0" size="0.006" rgba="0 1 0 1" group="2"/>

    <body name="pad" pos="0 0 0.08">
      <inertial pos="0 0 0" mass="0.05" diaginertia="1.3e-5 1.3e-5 2.25e-5"/>
      <joint name="pad_slide" type="slide" axis="0 0 1" limited="true" range="-0.015 0.015"
             stiffness="2000" springref="0" damping="10" armature="0"/>
      <geom name="pad_geom" type="cylinder" size="0.03 0.01" contype="0" conaffinity="0"
            group="1" density="0" rgba="0.95 0.8 0.2 1"/>
    </body>
  </body>
</mujoco>
