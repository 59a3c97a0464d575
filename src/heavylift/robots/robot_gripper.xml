<mujoco model="heavylift_upper_body_gripper">
  <!-- 19-DOF upper-body dual-arm robot of heavylift with a two-finger parallel gripper on each wrist
       (the Table 2 experiment variant of robot.xml: the same joints, links and masses, 52 kg above
       the F/T sensor; only the flat palm pads are replaced by grippers of the same 0.40 kg).
       Units: m, kg, s, rad, N, N*m.
       Frame: origin at the base F/T sensor (top face of the base plate), x forward, y left, z up.
       Every body carries an explicit <inertial>; geoms are collision/visual shapes with no mass. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="100"/>
  <default>
    <geom density="0" rgba="0.75 0.77 0.8 1" contype="0" conaffinity="0"/>
    <joint damping="1.0" armature="0.05" limited="true"/>
    <motor ctrllimited="true"/>
    <default class="visual"><geom contype="0" conaffinity="0" rgba="0.35 0.38 0.42 1"/></default>
    <default class="link"><geom rgba="0.75 0.77 0.8 1"/></default>
    <default class="palm"><geom contype="1" conaffinity="1" condim="6" friction="1.0 0.02 0.002" rgba="0.2 0.2 0.22 1" solref="0.002 1" solimp="0.99 0.999 0.001"/></default>
    <default class="trunk_yaw"><joint damping="4" armature="0.2"/></default>
    <default class="trunk_pitch"><joint damping="6" armature="0.3"/></default>
    <default class="girdle"><joint damping="2" armature="0.1"/></default>
    <default class="shoulder"><joint damping="2" armature="0.1"/></default>
    <default class="shoulder_yaw"><joint damping="1" armature="0.05"/></default>
    <default class="elbow"><joint damping="1" armature="0.05"/></default>
    <default class="wrist"><joint damping="0.3" armature="0.02"/></default>
    <!-- finger slides: the joint coordinate is the closing travel from fully open [m];
         armature stands for the finger drive's reflected inertia [kg] -->
    <default class="finger"><joint type="slide" range="0 0.030" damping="40" armature="0.1"/></default>
    <default class="finger_pad"><geom contype="1" conaffinity="1" condim="4" friction="1.0 0.02 0.002" rgba="0.2 0.2 0.22 1" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>
  </default>
  <worldbody>
    <body name="base">
      <inertial pos="-0.0500 0.0000 0.0700" mass="6.0000" diaginertia="0.054800 0.054800 0.090000"/>
      <site name="ft_sensor" size="0.02" rgba="0.9 0.8 0.1 1"/>
      <geom class="visual" type="cylinder" size="0.13 0.06" pos="-0.03 0 0.06"/>
      <body name="waist_yaw_link" pos="0 0 0.140">
        <joint name="waist_yaw" class="trunk_yaw" axis="0 0 1" range="-1.0 1.0"/>
        <inertial pos="0.0000 0.0000 0.0300" mass="2.0000" diaginertia="0.005417 0.005417 0.010000"/>
        <geom class="visual" type="cylinder" size="0.10 0.025" pos="0 0 0.025"/>
        <body name="lower_torso" pos="0 0 0.060">
          <joint name="waist_pitch" class="trunk_pitch" axis="0 1 0" range="-1.4 1.4"/>
          <inertial pos="0.0000 0.0000 0.1700" mass="12.0000" diaginertia="0.183200 0.155600 0.107600"/>
          <geom class="link" type="capsule" fromto="0 -0.07 0.170 0 0.07 0.170" size="0.10"/>
          <body name="chest" pos="0 0 0.340">
            <joint name="chest_pitch" class="trunk_pitch" axis="0 1 0" range="-0.6 2.3"/>
            <inertial pos="-0.0500 0.0000 0.2000" mass="23.4000" diaginertia="0.564720 0.424320 0.365040"/>
            <geom class="link" type="box" size="0.10 0.17 0.14" pos="-0.02 0 0.17"/>
            <geom class="visual" type="sphere" size="0.09" pos="0 0 0.410"/>
            <geom class="visual" type="box" size="0.06 0.12 0.12" pos="-0.15 0 0.18" rgba="0.2 0.3 0.5 1"/>

        <body name="left_girdle" pos="0 0.100 0.320">
          <joint name="left_shoulder_girdle" class="girdle" axis="0 0 1" range="-1.0 1.0"/>
          <inertial pos="0.0000 0.0750 0.0000" mass="0.6000" diaginertia="0.001365 0.001365 0.000480"/>
          <geom class="link" type="capsule" fromto="0 0 0 0 0.150 0" size="0.045"/>
          <body name="left_shoulder_pitch_link" pos="0 0.150 0">
            <joint name="left_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3.0 1.2"/>
            <inertial pos="0.0000 0.0000 0.0000" mass="0.5000" diaginertia="0.000800 0.000800 0.000800"/>
            <geom class="visual" type="sphere" size="0.055"/>
            <body name="left_shoulder_roll_link">
              <joint name="left_shoulder_roll" class="shoulder" axis="1 0 0" range="-0.5 2.8"/>
              <inertial pos="0.0000 0.0000 -0.0300" mass="0.4000" diaginertia="0.000600 0.000600 0.000600"/>
              <body name="left_upper_arm">
                <joint name="left_shoulder_yaw" class="shoulder_yaw" axis="0 0 1" range="-2.0 2.0"/>
                <inertial pos="0.0000 0.0000 -0.1620" mass="1.1000" diaginertia="0.012320 0.012320 0.000880"/>
                <geom class="link" type="capsule" fromto="0 0 -0.03 0 0 -0.330" size="0.04"/>
                <body name="left_elbow_link" pos="0 0 -0.360">
                  <joint name="left_elbow" class="elbow" axis="0 1 0" range="-2.6 0.05"/>
                  <inertial pos="0.0000 0.0000 -0.0200" mass="0.3000" diaginertia="0.000300 0.000300 0.000300"/>
                  <geom class="visual" type="sphere" size="0.042"/>
                  <body name="left_forearm">
                    <joint name="left_wrist_yaw" class="wrist" axis="0 0 1" range="-2.0 2.0"/>
                    <inertial pos="0.0000 0.0000 -0.1485" mass="0.7000" diaginertia="0.006567 0.006567 0.000429"/>
                    <geom class="link" type="capsule" fromto="0 0 -0.03 0 0 -0.310" size="0.035"/>
                    <body name="left_wrist_pitch_link" pos="0 0 -0.330">
                      <joint name="left_wrist_pitch" class="wrist" axis="0 1 0" range="-1.6 1.6"/>
                      <inertial pos="0.0000 0.0000 0.0000" mass="0.3000" diaginertia="0.000200 0.000200 0.000200"/>
                      <geom class="visual" type="sphere" size="0.03"/>
                      <body name="left_palm">
                        <joint name="left_wrist_roll" class="wrist" axis="1 0 0" range="-1.6 1.6"/>
                        <!-- gripper base at the wrist flange: 0.30 kg; with the two 0.05 kg fingers
                             the hand weighs the 0.40 kg of robot.xml's flat palm -->
                        <inertial pos="0.0000 0.0000 -0.0325" mass="0.3000" diaginertia="0.000106 0.000266 0.000340"/>
                        <geom class="visual" type="box" size="0.050 0.030 0.0125" pos="0 0 -0.0325"/>
                        <!-- grasp centre, where the controller aims the hand: midway between the jaws,
                             0.105 m ahead of the gripper base, so a plate gripped there by its end
                             clears the base with up to 0.10 m of its width behind the grasp point -->
                        <site name="left_palm" pos="0 0 -0.150" size="0.012" rgba="1 0.3 0.1 1"/>
                        <body name="left_finger_upper" pos="0.036 0 -0.120">
                          <joint name="left_finger_upper" class="finger" axis="-1 0 0"/>
                          <inertial pos="0 0 0" mass="0.0500" diaginertia="0.0000967 0.0000823 0.0000156"/>
                          <geom name="left_finger_upper_pad" class="finger_pad" type="box" size="0.006 0.030 0.070"/>
                        </body>
                        <body name="left_finger_lower" pos="-0.036 0 -0.120">
                          <joint name="left_finger_lower" class="finger" axis="1 0 0"/>
                          <inertial pos="0 0 0" mass="0.0500" diaginertia="0.0000967 0.0000823 0.0000156"/>
                          <geom name="left_finger_lower_pad" class="finger_pad" type="box" size="0.006 0.030 0.070"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>

        <body name="right_girdle" pos="0 -0.100 0.320">
          <joint name="right_shoulder_girdle" class="girdle" axis="0 0 1" range="-1.0 1.0"/>
          <inertial pos="0.0000 -0.0750 0.0000" mass="0.6000" diaginertia="0.001365 0.001365 0.000480"/>
          <geom class="link" type="capsule" fromto="0 0 0 0 -0.150 0" size="0.045"/>
          <body name="right_shoulder_pitch_link" pos="0 -0.150 0">
            <joint name="right_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3.0 1.2"/>
            <inertial pos="0.0000 0.0000 0.0000" mass="0.5000" diaginertia="0.000800 0.000800 0.000800"/>
            <geom class="visual" type="sphere" size="0.055"/>
            <body name="right_shoulder_roll_link">
              <joint name="right_shoulder_roll" class="shoulder" axis="1 0 0" range="-2.8 0.5"/>
              <inertial pos="0.0000 0.0000 -0.0300" mass="0.4000" diaginertia="0.000600 0.000600 0.000600"/>
              <body name="right_upper_arm">
                <joint name="right_shoulder_yaw" class="shoulder_yaw" axis="0 0 1" range="-2.0 2.0"/>
                <inertial pos="0.0000 0.0000 -0.1620" mass="1.1000" diaginertia="0.012320 0.012320 0.000880"/>
                <geom class="link" type="capsule" fromto="0 0 -0.03 0 0 -0.330" size="0.04"/>
                <body name="right_elbow_link" pos="0 0 -0.360">
                  <joint name="right_elbow" class="elbow" axis="0 1 0" range="-2.6 0.05"/>
                  <inertial pos="0.0000 0.0000 -0.0200" mass="0.3000" diaginertia="0.000300 0.000300 0.000300"/>
                  <geom class="visual" type="sphere" size="0.042"/>
                  <body name="right_forearm">
                    <joint name="right_wrist_yaw" class="wrist" axis="0 0 1" range="-2.0 2.0"/>
                    <inertial pos="0.0000 0.0000 -0.1485" mass="0.7000" diaginertia="0.006567 0.006567 0.000429"/>
                    <geom class="link" type="capsule" fromto="0 0 -0.03 0 0 -0.310" size="0.035"/>
                    <body name="right_wrist_pitch_link" pos="0 0 -0.330">
                      <joint name="right_wrist_pitch" class="wrist" axis="0 1 0" range="-1.6 1.6"/>
                      <inertial pos="0.0000 0.0000 0.0000" mass="0.3000" diaginertia="0.000200 0.000200 0.000200"/>
                      <geom class="visual" type="sphere" size="0.03"/>
                      <body name="right_palm">
                        <joint name="right_wrist_roll" class="wrist" axis="1 0 0" range="-1.6 1.6"/>
                        <!-- gripper base at the wrist flange: 0.30 kg; with the two 0.05 kg fingers
                             the hand weighs the 0.40 kg of robot.xml's flat palm -->
                        <inertial pos="0.0000 0.0000 -0.0325" mass="0.3000" diaginertia="0.000106 0.000266 0.000340"/>
                        <geom class="visual" type="box" size="0.050 0.030 0.0125" pos="0 0 -0.0325"/>
                        <!-- grasp centre, where the controller aims the hand: midway between the jaws,
                             0.105 m ahead of the gripper base, so a plate gripped there by its end
                             clears the base with up to 0.10 m of its width behind the grasp point -->
                        <site name="right_palm" pos="0 0 -0.150" size="0.012" rgba="1 0.3 0.1 1"/>
                        <body name="right_finger_upper" pos="0.036 0 -0.120">
                          <joint name="right_finger_upper" class="finger" axis="-1 0 0"/>
                          <inertial pos="0 0 0" mass="0.0500" diaginertia="0.0000967 0.0000823 0.0000156"/>
                          <geom name="right_finger_upper_pad" class="finger_pad" type="box" size="0.006 0.030 0.070"/>
                        </body>
                        <body name="right_finger_lower" pos="-0.036 0 -0.120">
                          <joint name="right_finger_lower" class="finger" axis="1 0 0"/>
                          <inertial pos="0 0 0" mass="0.0500" diaginertia="0.0000967 0.0000823 0.0000156"/>
                          <geom name="right_finger_lower_pad" class="finger_pad" type="box" size="0.006 0.030 0.070"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <!-- the palms never squeeze each other: only the object lies between them -->
    <exclude body1="left_palm" body2="right_palm"/>
    <!-- a closed empty gripper: its jaws meet without a contact force between them -->
    <exclude body1="left_finger_upper" body2="left_finger_lower"/>
    <exclude body1="right_finger_upper" body2="right_finger_lower"/>
  </contact>
  <actuator>
    <motor name="left_shoulder_girdle" joint="left_shoulder_girdle" ctrlrange="-200 200"/>
    <motor name="left_shoulder_pitch" joint="left_shoulder_pitch" ctrlrange="-300 300"/>
    <motor name="left_shoulder_roll" joint="left_shoulder_roll" ctrlrange="-250 250"/>
    <motor name="left_shoulder_yaw" joint="left_shoulder_yaw" ctrlrange="-120 120"/>
    <motor name="left_elbow" joint="left_elbow" ctrlrange="-200 200"/>
    <motor name="left_wrist_yaw" joint="left_wrist_yaw" ctrlrange="-60 60"/>
    <motor name="left_wrist_pitch" joint="left_wrist_pitch" ctrlrange="-60 60"/>
    <motor name="left_wrist_roll" joint="left_wrist_roll" ctrlrange="-60 60"/>
    <motor name="right_shoulder_girdle" joint="right_shoulder_girdle" ctrlrange="-200 200"/>
    <motor name="right_shoulder_pitch" joint="right_shoulder_pitch" ctrlrange="-300 300"/>
    <motor name="right_shoulder_roll" joint="right_shoulder_roll" ctrlrange="-250 250"/>
    <motor name="right_shoulder_yaw" joint="right_shoulder_yaw" ctrlrange="-120 120"/>
    <motor name="right_elbow" joint="right_elbow" ctrlrange="-200 200"/>
    <motor name="right_wrist_yaw" joint="right_wrist_yaw" ctrlrange="-60 60"/>
    <motor name="right_wrist_pitch" joint="right_wrist_pitch" ctrlrange="-60 60"/>
    <motor name="right_wrist_roll" joint="right_wrist_roll" ctrlrange="-60 60"/>
    <motor name="waist_yaw" joint="waist_yaw" ctrlrange="-150 150"/>
    <motor name="waist_pitch" joint="waist_pitch" ctrlrange="-500 500"/>
    <motor name="chest_pitch" joint="chest_pitch" ctrlrange="-400 400"/>
    <!-- the grippers: position servos on the finger slides, not among the controller's 19 joints.
         ctrl = closing travel [m]: 0 open (jaws 0.06 m apart), 0.030 closed (jaws meet); on a
         0.02 m plate the jaws stop 0.010 m short of the target, which squeezes with kp*0.010 = 100 N. -->
    <position name="left_finger_upper" joint="left_finger_upper" kp="10000" ctrlrange="0 0.030" forcerange="-150 150"/>
    <position name="left_finger_lower" joint="left_finger_lower" kp="10000" ctrlrange="0 0.030" forcerange="-150 150"/>
    <position name="right_finger_upper" joint="right_finger_upper" kp="10000" ctrlrange="0 0.030" forcerange="-150 150"/>
    <position name="right_finger_lower" joint="right_finger_lower" kp="10000" ctrlrange="0 0.030" forcerange="-150 150"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
  <keyframe>
    <!-- job pose of robot.xml (same joint angles), grippers open: grasp centres at about (0.38, +-0.21, 0.45) m -->
    <key name="home" qpos="-0.0000 0.0487 0.1008 0.1687 0.0806 0.2910 -0.5865 -1.6386 0.1338 -0.2967 0.4344 0 0 -0.1687 0.0806 -0.2910 0.5865 -1.6386 -0.1338 -0.2967 -0.4344 0 0"/>
  </keyframe>
</mujoco>
