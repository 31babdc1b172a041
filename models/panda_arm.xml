<!--
  panda_arm.xml : 7-DOF Franka Emika Panda style arm (torque controlled), written for the
  force-controlled wiping benchmark. Included by every wiping scene (scene_base.xml).

  Kinematics: Craig / modified Denavit-Hartenberg parameters published by Franka Emika:
      joint i :  a_(i-1)   d_i     alpha_(i-1)
        1        0        0.333     0
        2        0        0         -pi/2
        3        0        0.316     +pi/2
        4        0.0825   0         +pi/2
        5       -0.0825   0.384     -pi/2
        6        0        0         +pi/2
        7        0.088    0         +pi/2
      flange     0        0.107     0
  Body i frame = RotX(alpha_(i-1)) * TransX(a_(i-1)) * TransZ(d_i) relative to body i-1, so
  pos = (a, -d sin(alpha), d cos(alpha)), quat = RotX(alpha); every joint turns about its local z.
  rotX(+90 deg) = "0.7071068 0.7071068 0 0", rotX(-90 deg) = "0.7071068 -0.7071068 0 0".

  Dynamics: link masses, centres of mass and inertia tensors (about the COM, link frame) as
  published for the Panda (franka_description / Franka datasheet values, the starting point
  used by Gaz et al. 2019, RA-L 4(4), "Dynamic identification of the Franka Emika Panda robot
  with retrieval of feasible parameters using penalty-based optimization").
  MuJoCo fullinertia order: ixx iyy izz ixy ixz iyz.

  Joint ranges (rad): Panda datasheet. Torque limits (Nm): 87 87 87 87 12 12 12 -> motor ctrlrange.
  Joint damping / armature (our choice, not identified values):
    armature 0.1 kg m^2 (joints 1-4), 0.05 (joints 5-7): stands in for the reflected rotor
      inertia of the geared drives and keeps the light wrist well conditioned for a 500 Hz
      torque loop at 1 kHz physics.
    damping 0.5 Nms/rad (joints 1-4), 0.2 (joints 5-7): small viscous joint friction; the
      controller supplies the real damping.
  Collisions: each link has a drawn geom (class "visual", contype 0) and a collision geom of
  the same shape (class "collision", contype 2), as MuJoCo Menagerie's models do; the collision
  geoms meet only the surface and its rig, so that a link touching it stops the run. The pad's
  contact is the scene's explicit <pair>.

  This file loads alone (the arm and its tool on a fixed base, `mujoco.MjModel.from_xml_path`);
  the wiping scenes include it.
-->
<mujoco model="panda_arm">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="panda">
      <joint type="hinge" axis="0 0 1" limited="true" armature="0.1" damping="0.5"/>
      <default class="panda_wrist">
        <joint armature="0.05" damping="0.2"/>
      </default>
    </default>
    <!-- Menagerie's split: every link has a drawn geom (class "visual": contype 0, group 2,
         never in contact) and a collision geom of the same shape (class "collision": group 3,
         hidden in the viewer). The collision geoms meet the surface and its rig (contype bit 2
         against their conaffinity bit 2) and not each other (conaffinity 0): a wrong
         orientation that brings a link or the holder onto the surface is a real contact, and
         the driver stops the run naming the geom. Neither class has mass (density 0): the
         links' <inertial> elements carry it. -->
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.92 0.92 0.95 1"/>
      <default class="visual_dark">
        <geom rgba="0.25 0.25 0.28 1"/>
      </default>
    </default>
    <default class="collision">
      <geom contype="2" conaffinity="0" group="3" density="0"/>
    </default>
  </default>

  <worldbody>
    <!-- base (link0) at the world origin, x forward -->
    <body name="link0" pos="0 0 0">
      <inertial pos="-0.041018 -0.00014 0.049974" mass="0.629769"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom class="visual_dark" type="cylinder" size="0.09 0.05" pos="0 0 0.05"/>
      <geom class="collision" type="cylinder" size="0.09 0.05" pos="0 0 0.05"/>
      <geom class="visual" type="capsule" size="0.06" fromto="0 0 0.1 0 0 0.2"/>
      <geom class="collision" type="capsule" size="0.06" fromto="0 0 0.1 0 0 0.2"/>

      <body name="link1" pos="0 0 0.333">
        <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" class="panda" range="-2.8973 2.8973"/>
        <geom class="visual" type="capsule" size="0.06" fromto="0 0 -0.13 0 0 -0.02"/>
        <geom class="collision" type="capsule" size="0.06" fromto="0 0 -0.13 0 0 -0.02"/>

        <body name="link2" pos="0 0 0" quat="0.7071068 -0.7071068 0 0">
          <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" class="panda" range="-1.7628 1.7628"/>
          <geom class="visual" type="capsule" size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
          <geom class="collision" type="capsule" size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
          <geom class="visual" type="capsule" size="0.055" fromto="0 0 0 0 -0.2 0"/>
          <geom class="collision" type="capsule" size="0.055" fromto="0 0 0 0 -0.2 0"/>

          <body name="link3" pos="0 -0.316 0" quat="0.7071068 0.7071068 0 0">
            <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" class="panda" range="-2.8973 2.8973"/>
            <geom class="visual" type="capsule" size="0.055" fromto="0 0 -0.12 0 0 0"/>
            <geom class="collision" type="capsule" size="0.055" fromto="0 0 -0.12 0 0 0"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 0 0.0825 0 0"/>
            <geom class="collision" type="capsule" size="0.05" fromto="0 0 0 0.0825 0 0"/>

            <body name="link4" pos="0.0825 0 0" quat="0.7071068 0.7071068 0 0">
              <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" class="panda" range="-3.0718 -0.0698"/>
              <geom class="visual_dark" type="cylinder" size="0.055 0.06" pos="0 0 0"/>
              <geom class="collision" type="cylinder" size="0.055 0.06" pos="0 0 0"/>
              <geom class="visual" type="capsule" size="0.05" fromto="0 0 0 -0.0825 0.12 0"/>
              <geom class="collision" type="capsule" size="0.05" fromto="0 0 0 -0.0825 0.12 0"/>

              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071068 -0.7071068 0 0">
                <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" class="panda_wrist" range="-2.8973 2.8973"/>
                <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.26 0 0 -0.02"/>
                <geom class="collision" type="capsule" size="0.05" fromto="0 0 -0.26 0 0 -0.02"/>

                <body name="link6" pos="0 0 0" quat="0.7071068 0.7071068 0 0">
                  <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" class="panda_wrist" range="-0.0175 3.7525"/>
                  <geom class="visual_dark" type="cylinder" size="0.05 0.05" pos="0 0 0"/>
                  <geom class="collision" type="cylinder" size="0.05 0.05" pos="0 0 0"/>
                  <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0.088 0 0"/>
                  <geom class="collision" type="capsule" size="0.045" fromto="0 0 0 0.088 0 0"/>

                  <body name="link7" pos="0.088 0 0" quat="0.7071068 0.7071068 0 0">
                    <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" class="panda_wrist" range="-2.8973 2.8973"/>
                    <geom class="visual" type="cylinder" size="0.045 0.04" pos="0 0 0.06"/>
                    <geom class="collision" type="cylinder" size="0.045 0.04" pos="0 0 0.06"/>
                    <geom class="visual_dark" type="cylinder" size="0.035 0.0035" pos="0 0 0.1035"/>
                    <geom class="collision" type="cylinder" size="0.035 0.0035" pos="0 0 0.1035"/>

                    <!-- flange: d = 0.107 along link7 z; the tool is bolted here -->
                    <include file="wiping_tool.xml"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- pure joint-torque motors, gear 1, clipped to the Panda torque limits -->
    <motor name="motor1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="motor2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="motor3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="motor4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="motor5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="motor6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="motor7" joint="joint7" gear="1" ctrllimited="true" ctrlrange="-12 12"/>
  </actuator>
</mujoco>
