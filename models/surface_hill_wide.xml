<!-- surface_hill_wide.xml: the surface rig of surface_plane.xml (tilt hinge + normal slide) carrying the
     height field `hill_wide` (surface_hill_wide_hfield.xml): a plane with a smooth 9 mm hill (sigma 4 cm)
     at P that the controller does not know; a scene of the tuning set only, never judged by a report table. Included inside <worldbody> by
     wiping_scene_hill_wide.xml; see README.md. -->
<mujoco>
    <!--
      Surface rig. Pivot P = (0.55, 0, 0.55) (world). Chosen by IK: the pad can reach a +-10 cm square
      around P (pad normal against the surface, 1-2 cm standoff) at tilts 0/30/60/90 deg with
      >= 0.1 rad joint-limit margin; lower pivots make the 90 deg wall unreachable (joint 6/4 limits).
      surface_mount: at P, hinge surface_tilt about world y with axis (0,-1,0), so that a
        POSITIVE tilt turns the surface normal from +z toward -x (facing the robot):
        n(tilt) = (-sin tilt, 0, cos tilt); at +90 deg the surface is a wall facing the robot.
      surface: slide surface_shift along the (tilted) surface normal, +shift = outward.
      Both bodies have gravcomp="1" and their COM at the joint axes, so the servos carry no
      static gravity load (their steady error is due to the contact force only).
      The surface top face passes through P when surface_shift = 0.
    -->
    <body name="surface_mount" pos="0.55 0 0.55">
      <inertial pos="0 0 0" mass="2.0" diaginertia="0.02 0.02 0.02"/>
      <joint name="surface_tilt" type="hinge" axis="0 -1 0" range="-1.74533 1.74533"
             damping="0" armature="0"/>
      <geom type="cylinder" size="0.015 0.3" quat="0.7071068 0.7071068 0 0" group="1"
            rgba="0.3 0.3 0.3 1" density="0"/>
      <body name="surface" pos="0 0 0" gravcomp="1">
        <!-- 4 kg, box-like inertia of a 0.5 x 0.5 x 0.02 slab, COM put at P -->
        <inertial pos="0 0 0" mass="4.0" diaginertia="0.0835 0.0835 0.1667"/>
        <joint name="surface_shift" type="slide" axis="0 0 1" range="-0.05 0.05"/>
        <!-- the height field of surface_hill_wide_hfield.xml: zero level through P, hill up to 9 mm -->
        <geom name="surface_geom" type="hfield" hfield="hill_wide" pos="0 0 0"
              contype="0" conaffinity="2" density="0" rgba="0.6 0.55 0.7 1"/>
        <!-- z = outward normal, x = in-plane (world x at zero tilt), y = world y -->
        <site name="surface_frame" pos="0 0 0" quat="1 0 0 0" size="0.01" rgba="0 0 1 1" group="2"/>
      </body>
    </body>
</mujoco>
