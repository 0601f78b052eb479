<?xml version="1.0"?>
<!--
  KUKA youBot, primitive shapes, for dftseq's pybullet world (no meshes).
  Dimensions and limits: Webots youBot (zero = arm upright, limits centred), masses from the ROS
  youbot_description; see /work/shared/reference/youbot-pybullet.md sections 2 and 13.1.
  The omnidirectional base is exact through three virtual planar joints (base_x, base_y prismatic,
  base_yaw continuous) on a fixed world root (reference section 4, option a): the base never touches
  the floor, wheels are visual only. Arm joint 5 (wrist roll) is frozen (fixed joint), as the paper's
  arm is a rotating platform (joint 1) plus a 3-DOF RRR arm (joints 2-4). Inertial origins of the frame
  links (tcp, camera, IR) are at the link origin so calculateJacobian is taken at the frame.
-->
<robot name="youbot">
  <material name="orange"><color rgba="0.95 0.45 0.05 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="darkgrey"><color rgba="0.3 0.3 0.3 1"/></material>
  <material name="silver"><color rgba="0.75 0.75 0.78 1"/></material>

  <link name="world_root">
    <inertial><mass value="0.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="base_x_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="base_y_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <!-- virtual planar joints; their origin is the top of the base, 0.105 m above the floor -->
  <joint name="base_x" type="prismatic">
    <parent link="world_root"/><child link="base_x_link"/>
    <origin xyz="0 0 0.105" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-50" upper="50" effort="500" velocity="1.0"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/><child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-50" upper="50" effort="500" velocity="1.0"/>
  </joint>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="200" velocity="2.0"/>
  </joint>

  <!-- base: 0.56 x 0.34 x 0.09 m, 22 kg, origin at its top surface -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.045"/><mass value="22.0"/>
      <inertia ixx="0.227" ixy="0" ixz="0" iyy="0.590" iyz="0" izz="0.787"/>
    </inertial>
    <visual><origin xyz="0 0 -0.045"/><geometry><box size="0.56 0.34 0.09"/></geometry><material name="orange"/></visual>
    <visual><origin xyz="0.228 0.195 -0.055" rpy="1.5708 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry><material name="black"/></visual>
    <visual><origin xyz="0.228 -0.195 -0.055" rpy="1.5708 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry><material name="black"/></visual>
    <visual><origin xyz="-0.228 0.195 -0.055" rpy="1.5708 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry><material name="black"/></visual>
    <visual><origin xyz="-0.228 -0.195 -0.055" rpy="1.5708 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry><material name="black"/></visual>
    <visual><origin xyz="0.262 0 0.02"/><geometry><box size="0.03 0.12 0.04"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 -0.045"/><geometry><box size="0.56 0.34 0.09"/></geometry></collision>
  </link>

  <!-- arm mount plate (arm link 0) on top of the base -->
  <joint name="arm_mount" type="fixed">
    <parent link="base_link"/><child link="arm_link_0"/><origin xyz="0.156 0 0"/>
  </joint>
  <link name="arm_link_0">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.961"/><inertia ixx="0.0013" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0016"/></inertial>
    <visual><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.06" length="0.07"/></geometry><material name="darkgrey"/></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.06" length="0.07"/></geometry></collision>
  </link>

  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0 0 0.077"/><axis xyz="0 0 1"/>
    <limit lower="-2.9496" upper="2.9496" effort="9.5" velocity="1.5708"/>
  </joint>
  <link name="arm_link_1">
    <inertial><origin xyz="0.015 0 0.035"/><mass value="1.390"/><inertia ixx="0.0029" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0032"/></inertial>
    <visual><origin xyz="0.015 0 0.035"/><geometry><box size="0.09 0.08 0.07"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.015 0 0.035"/><geometry><box size="0.09 0.08 0.07"/></geometry></collision>
  </link>

  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.070"/><axis xyz="0 -1 0"/>
    <limit lower="-1.13446" upper="1.5708" effort="9.5" velocity="1.5708"/>
  </joint>
  <link name="arm_link_2">
    <inertial><origin xyz="0 0 0.0775"/><mass value="1.318"/><inertia ixx="0.0029" ixy="0" ixz="0" iyy="0.0029" iyz="0" izz="0.0006"/></inertial>
    <visual><origin xyz="0 0 0.0775"/><geometry><box size="0.05 0.07 0.175"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.0775"/><geometry><box size="0.05 0.07 0.175"/></geometry></collision>
  </link>

  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155"/><axis xyz="0 -1 0"/>
    <limit lower="-2.63545" upper="2.54818" effort="6.0" velocity="1.5708"/>
  </joint>
  <link name="arm_link_3">
    <inertial><origin xyz="0 0 0.0675"/><mass value="0.821"/><inertia ixx="0.0013" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0.0675"/><geometry><box size="0.05 0.06 0.155"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.0675"/><geometry><box size="0.05 0.06 0.155"/></geometry></collision>
  </link>

  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135"/><axis xyz="0 -1 0"/>
    <limit lower="-1.78024" upper="1.78024" effort="2.0" velocity="1.5708"/>
  </joint>
  <link name="arm_link_4">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.769"/><inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><box size="0.05 0.05 0.081"/></geometry><material name="darkgrey"/></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.05 0.05 0.081"/></geometry></collision>
  </link>

  <!-- wrist roll, frozen at 0 -->
  <joint name="arm_joint_5" type="fixed">
    <parent link="arm_link_4"/><child link="arm_link_5"/><origin xyz="0 0 0.081"/>
  </joint>
  <link name="arm_link_5">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.687"/><inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0003"/></inertial>
    <visual><origin xyz="0 0 0.055"/><geometry><box size="0.05 0.10 0.07"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0.06"/><geometry><box size="0.05 0.10 0.05"/></geometry></collision>
  </link>

  <!-- two prismatic fingers, 0.09 m beyond link 5; gap = 0.021 + 2 * opening (21-71 mm) -->
  <joint name="finger_left" type="prismatic">
    <parent link="arm_link_5"/><child link="finger_left_link"/>
    <origin xyz="0 0.0105 0.09"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.025" effort="10" velocity="0.05"/>
  </joint>
  <link name="finger_left_link">
    <contact><lateral_friction value="1.0"/><spinning_friction value="0.001"/></contact>
    <inertial><origin xyz="0 0.006 0.0225"/><mass value="0.03"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><origin xyz="0 0.006 0.0225"/><geometry><box size="0.014 0.012 0.045"/></geometry><material name="silver"/></visual>
    <collision><origin xyz="0 0.006 0.0225"/><geometry><box size="0.014 0.012 0.045"/></geometry></collision>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="arm_link_5"/><child link="finger_right_link"/>
    <origin xyz="0 -0.0105 0.09"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.025" effort="10" velocity="0.05"/>
  </joint>
  <link name="finger_right_link">
    <contact><lateral_friction value="1.0"/><spinning_friction value="0.001"/></contact>
    <inertial><origin xyz="0 -0.006 0.0225"/><mass value="0.03"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><origin xyz="0 -0.006 0.0225"/><geometry><box size="0.014 0.012 0.045"/></geometry><material name="silver"/></visual>
    <collision><origin xyz="0 -0.006 0.0225"/><geometry><box size="0.014 0.012 0.045"/></geometry></collision>
  </link>

  <!-- tool centre point: between the finger pads, 0.115 m past link 5 -->
  <joint name="tcp_joint" type="fixed">
    <parent link="arm_link_5"/><child link="tcp"/><origin xyz="0 0 0.115"/>
  </joint>
  <link name="tcp">
    <inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
  </link>

  <!-- RGB(-D) camera at the front of the base, looking forward (x) -->
  <joint name="camera_joint" type="fixed">
    <parent link="base_link"/><child link="camera_link"/><origin xyz="0.29 0 0.05"/>
  </joint>
  <link name="camera_link">
    <inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
  </link>

  <!-- eight IR range sensors around the base hull (x axis = ray direction), 0.06 m above the floor -->
  <joint name="ir_0_joint" type="fixed"><parent link="base_link"/><child link="ir_0"/><origin xyz="0.28 0 -0.045" rpy="0 0 0"/></joint>
  <link name="ir_0"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_1_joint" type="fixed"><parent link="base_link"/><child link="ir_1"/><origin xyz="0.28 0.17 -0.045" rpy="0 0 0.7854"/></joint>
  <link name="ir_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_2_joint" type="fixed"><parent link="base_link"/><child link="ir_2"/><origin xyz="0 0.17 -0.045" rpy="0 0 1.5708"/></joint>
  <link name="ir_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_3_joint" type="fixed"><parent link="base_link"/><child link="ir_3"/><origin xyz="-0.28 0.17 -0.045" rpy="0 0 2.3562"/></joint>
  <link name="ir_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_4_joint" type="fixed"><parent link="base_link"/><child link="ir_4"/><origin xyz="-0.28 0 -0.045" rpy="0 0 3.1416"/></joint>
  <link name="ir_4"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_5_joint" type="fixed"><parent link="base_link"/><child link="ir_5"/><origin xyz="-0.28 -0.17 -0.045" rpy="0 0 -2.3562"/></joint>
  <link name="ir_5"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_6_joint" type="fixed"><parent link="base_link"/><child link="ir_6"/><origin xyz="0 -0.17 -0.045" rpy="0 0 -1.5708"/></joint>
  <link name="ir_6"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="ir_7_joint" type="fixed"><parent link="base_link"/><child link="ir_7"/><origin xyz="0.28 -0.17 -0.045" rpy="0 0 -0.7854"/></joint>
  <link name="ir_7"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
</robot>
