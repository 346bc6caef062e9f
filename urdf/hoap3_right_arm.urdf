<?xml version="1.0"?>
<!--
  Fujitsu HOAP-3: fixed torso and the 4-DOF right arm used by Guenter et al. (2007).

  Base frame "chest": x forward, y left, z up, origin on the chest axis at shoulder
  height (the waist is 0.125 m below and 0.035 m in front of it, so in a waist frame
  the chest origin sits at (-0.035, 0, 0.125)). Figures from the HOAP-3 instruction
  manual: shoulder joint centre 0.111 m right of the chest axis, upper arm 0.111 m,
  forearm to the hand end point 0.171 m. Joint ranges are the manual's mechanical
  ranges less the 1 degree software margin it asks for:
    shoulder pitch  -91 .. 151 deg  ->  -90 .. 150
    shoulder roll   -96 ..   1 deg  ->  -95 ..   0
    humeral roll    -91 ..  91 deg  ->  -90 ..  90
    elbow          -115 ..   1 deg  -> -114 ..   0
  At q = 0 the arm points straight forward. The capsule radii are an estimate
  (no public source gives them). The torso box is the one of reachrl's scenes.
-->
<robot name="hoap3_right_arm">
  <link name="chest">
    <collision>
      <origin xyz="-0.01 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.10 0.16 0.28"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="shoulder_pitch_link"/>
    <origin xyz="0 -0.111 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="2.6179938779914944" effort="10" velocity="3"/>
  </joint>
  <link name="shoulder_pitch_link"/>

  <joint name="shoulder_roll" type="revolute">
    <parent link="shoulder_pitch_link"/>
    <child link="shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6580627893946132" upper="0.0" effort="10" velocity="3"/>
  </joint>
  <link name="shoulder_roll_link"/>

  <joint name="humeral_roll" type="revolute">
    <parent link="shoulder_roll_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="3"/>
  </joint>
  <link name="upper_arm">
    <collision>
      <origin xyz="0.0555 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.025" length="0.111"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.111 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9896753472735356" upper="0.0" effort="10" velocity="3"/>
  </joint>
  <link name="forearm">
    <collision>
      <origin xyz="0.0855 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.022" length="0.171"/></geometry>
    </collision>
  </link>

  <joint name="hand_point" type="fixed">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.171 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand"/>
</robot>
