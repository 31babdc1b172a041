<!-- scene_common.xml: the contact pair, servos, sensors and keyframe every wiping scene shares.
     Included last by every wiping_scene*.xml, after the scene's <worldbody>. -->
<mujoco>
  <contact>
    <!-- the pad's only contact (the arm's collision geoms meet the surface only to stop the
         run, see panda_arm.xml); measured in MuJoCo 3.17 (README.md in this folder):
         condim 3 (normal + 2D sliding friction; torsional friction not needed for a flat pad),
         friction 0.3 (sponge on a smooth surface; 0.2..0.5 gave the same sliding figures),
         solref 0.02 1 (default normal softness, critically damped), elliptic cone (option),
         solreffriction 0.2 1: soft frictional impedance, avoids the slip-by-hopping of the
         default (0.02: 95% contact, 0.05: 98.7%, 0.2/0.5: 100%; see README.md).
         Friction of a pair is taken from the pair only (the geoms' own friction is ignored). -->
    <pair name="pad_surface" geom1="pad_geom" geom2="surface_geom" condim="3"
          friction="0.3 0.3 0.005 0.0001 0.0001" solref="0.02 1" solreffriction="0.2 1"/>
  </contact>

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

  <sensor>
    <force  name="wrist_force"  site="wrist_ft"/>
    <torque name="wrist_torque" site="wrist_ft"/>
    <framepos    name="surface_pos"    objtype="site" objname="surface_frame"/>
    <framequat   name="surface_quat"   objtype="site" objname="surface_frame"/>
    <framelinvel name="surface_linvel" objtype="site" objname="surface_frame"/>
    <frameangvel name="surface_angvel" objtype="site" objname="surface_frame"/>
    <framepos    name="tcp_pos"  objtype="site" objname="tcp"/>
    <framequat   name="tcp_quat" objtype="site" objname="tcp"/>
    <!-- wrist_force / wrist_torque: force / torque that link7 (parent) exerts on the tool subtree
         (tool + pad), expressed in the wrist_ft site frame (torque about the site). Measured: tool
         hanging straight down (site z = -z world) reads force (0, 0, -2.943) = +0.3 kg * 9.81 N
         upward in world. So: F_env_on_tool(world) = -(R_site * f + m_tool * g_vec), m_tool = 0.3 kg,
         g_vec = (0, 0, -9.81). -->
    <!-- contact_force: net force that pad_geom (geom1) exerts ON surface_geom (geom2), world frame.
         Pressing with N newtons on a surface of outward normal n reads -N n (e.g. (0, 0, -5) at
         tilt 0), so the normal force is N = -dot(contact_force, n).
         contact_pos: point of application of that net force (world frame), data="pos".
         data values accepted by MuJoCo 3.17: found, force, torque, dist, pos, normal, tangent. -->
    <contact name="contact_force" geom1="pad_geom" geom2="surface_geom" num="1"
             reduce="netforce" data="force"/>
    <contact name="contact_pos" geom1="pad_geom" geom2="surface_geom" num="1"
             reduce="netforce" data="pos"/>
  </sensor>
  <keyframe>
    <!-- home: tcp 5 cm above P = (0.55, 0, 0.60), pad z axis = -z world, surface joints 0.
         qpos = joint1..7, pad_slide, surface_tilt, surface_shift;
         ctrl = motor1..7 (gravity torques at this posture), surface_tilt_servo, surface_shift_servo -->
    <key name="home"
         qpos="0 0.0569 0 -1.3248 0 1.3817 0  0  0 0"
         ctrl="0 -27.375 0.055 18.666 0.684 1.953 0  0 0"/>
  </keyframe>
</mujoco>
