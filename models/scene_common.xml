<!-- scene_common.xml: the contact pair and sensors (scene_contact.xml), the surface rig's servos and
     the keyframe every wiping scene shares. Included last by every wiping_scene*.xml, after the
     scene's <worldbody>. -->
<mujoco>
  <include file="scene_contact.xml"/>

  <actuator>
    <!-- stiff position servos of the surface rig (ctrl = target angle [rad] / shift [m]).
         tilt:  kp 3e4 Nm/rad (3 Nm = 20 N at 15 cm -> 0.1 mrad), kv 110 (zeta ~1, I ~0.1 kg m^2)
         shift: kp 2e5 N/m (20 N -> 0.1 mm), kv 1800 (zeta ~1, m = 4 kg)
         PD servos lag a moving target by kv/kp * velocity (tilt: 3.7 ms, shift: 9 ms); a runner
         that wants zero lag can command ctrl = target + (kv/kp) * target_velocity. -->
    <position name="surface_tilt_servo" joint="surface_tilt" kp="30000" kv="110"
              ctrllimited="true" ctrlrange="-1.74533 1.74533"/>
    <position name="surface_shift_servo" joint="surface_shift" kp="200000" kv="1800"
              ctrllimited="true" ctrlrange="-0.05 0.05"/>
  </actuator>

  <keyframe>
    <!-- home: tcp 5 cm above P = (0.55, 0, 0.60), pad z axis = -z world, surface joints 0.
         qpos = joint1..7, pad_slide, surface_tilt, surface_shift;
         ctrl = motor1..7 (gravity torques at this posture), surface_tilt_servo, surface_shift_servo -->
    <key name="home"
         qpos="0 0.0569 0 -1.3248 0 1.3817 0  0  0 0"
         ctrl="0 -27.375 0.055 18.666 0.684 1.953 0  0 0"/>
  </keyframe>
</mujoco>
