<?xml version="1.0"?>
<!-- A seven-joint arm with the published link lengths and joint ranges of a
     KUKA LBR iiwa 7 R800 (base to shoulder 0.340 m, shoulder to elbow 0.400,
     elbow to wrist 0.400, wrist to flange 0.126; axes z y z y z y z; ranges
     +-170, +-120 and +-175 degrees). The collision meshes are reachrl's own:
     convex capsules around each link (examples/tasks/make_arm7.py writes
     them). Not the manufacturer's geometry: a worked example. -->
<robot name="arm7">
  <link name="link0">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://arm7/meshes/link0.stl"/></geometry>
    </collision>
  </link>
  <link name="link1">
    <collision><geometry><mesh filename="package://arm7/meshes/link1.stl"/></geometry></collision>
  </link>
  <link name="link2">
    <collision><geometry><mesh filename="package://arm7/meshes/link2.stl"/></geometry></collision>
  </link>
  <link name="link3">
    <collision><geometry><mesh filename="package://arm7/meshes/link3.stl"/></geometry></collision>
  </link>
  <link name="link4">
    <collision><geometry><mesh filename="package://arm7/meshes/link4.stl"/></geometry></collision>
  </link>
  <link name="link5">
    <collision><geometry><mesh filename="package://arm7/meshes/link5.stl"/></geometry></collision>
  </link>
  <link name="link6">
    <collision><geometry><mesh filename="package://arm7/meshes/link6.stl"/></geometry></collision>
  </link>
  <link name="link7">
    <collision><geometry><mesh filename="package://arm7/meshes/link7.stl"/></geometry></collision>
  </link>
  <link name="flange"/>

  <joint name="a1" type="revolute">
    <parent link="link0"/><child link="link1"/>
    <origin xyz="0 0 0.150" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="176" velocity="1.71"/>
  </joint>
  <joint name="a2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.190" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="176" velocity="1.71"/>
  </joint>
  <joint name="a3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.210" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="1.75"/>
  </joint>
  <joint name="a4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.190" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="110" velocity="2.27"/>
  </joint>
  <joint name="a5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.210" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="2.44"/>
  </joint>
  <joint name="a6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.190" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="40" velocity="3.14"/>
  </joint>
  <joint name="a7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="40" velocity="3.14"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/><child link="flange"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
