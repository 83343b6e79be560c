<?xml version="1.0"?>
<!-- A planar two-link arm for docs/authoring.md: x anterior, z up, every link frame at its proximal joint.
     shoulder: base -> upper_arm about -y, so that a positive angle (flexion) swings the arm forward;
     elbow: upper_arm -> forearm, 0.30 m below the shoulder, about -y (flexion positive); the hand is
     0.25 m below the elbow in the forearm's frame. Masses and inertias of a slender adult arm (uniform rods). -->
<robot name="two_link">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.52359878" upper="1.57079633" effort="0" velocity="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.0155" iyy="0.0155" izz="0.0009" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.30"/></geometry>
    </visual>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.44346095" effort="0" velocity="0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.0080" iyy="0.0080" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.25"/></geometry>
    </visual>
  </link>
</robot>
