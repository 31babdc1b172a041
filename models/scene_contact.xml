<!-- scene_contact.xml: the pad's contact pair and the sensors every scene shares, the wiping
     scenes (through scene_common.xml) and the two-arm scene (bimanual_scene.xml) alike. -->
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
</mujoco>
