<?xml version="1.0" encoding="utf-8"?>
<!--
  UFACTORY xArm6 with a parallel two-finger gripper of the xArm Gripper's
  stroke and a wrist camera, for wiser.

  Written for this project from published facts (see README.md beside this
  file): joint origins, axes, limits, link masses and inertias are UFACTORY's
  published xArm6 values (xarm_description in xArm-Developer/xarm_ros2); the
  gripper is a parallel-jaw stand-in for the xArm Gripper's linkage, with its
  stroke (0-85 mm between the pads), its TCP offset (0.172 m from the flange)
  and its lumped mass.

  Geometry is primitives only (no meshes): light aluminium-grey shells, dark
  joint caps, a white gripper with dark fingers. Collision geometry exists only
  on the gripper body and the finger pads, as on the Panda.

  Units: metres, radians, kilograms, kg m^2.
-->
<robot name="xarm6">

  <material name="xarm_shell">
    <color rgba="0.86 0.87 0.89 1"/>
  </material>
  <material name="xarm_cap">
    <color rgba="0.22 0.23 0.25 1"/>
  </material>
  <material name="xarm_flange">
    <color rgba="0.45 0.45 0.47 1"/>
  </material>
  <material name="xarm_gripper_white">
    <color rgba="0.90 0.92 0.93 1"/>
  </material>
  <material name="xarm_finger_black">
    <color rgba="0.40 0.40 0.42 1"/>
  </material>
  <material name="xarm_pad_rubber">
    <color rgba="0.07 0.07 0.07 1"/>
  </material>
  <material name="wrist_camera_black">
    <color rgba="0.10 0.10 0.11 1"/>
  </material>
  <material name="wrist_camera_glass">
    <color rgba="0.05 0.07 0.12 1"/>
  </material>

  <!-- link_base: the base on the floor, z up, +x forward. -->
  <link name="link_base">
    <inertial>
      <origin xyz="0 0 0.09103" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.00494875" ixy="-3.5e-06" ixz="1.25e-05"
               iyy="0.00494174" iyz="1.67e-06" izz="0.002219"/>
    </inertial>
    <visual name="base_foot">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.02"/></geometry>
      <material name="xarm_cap"/>
    </visual>
    <visual name="base_column">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.11"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="joint1_cap">
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.064" length="0.02"/></geometry>
      <material name="xarm_cap"/>
    </visual>
  </link>

  <!-- link1: the column from the base up to the shoulder (0.267 above the    -->
  <!-- floor); joint 2 turns about its +y.                                    -->
  <link name="link1">
    <inertial>
      <origin xyz="-0.002 0.02692 -0.01332" rpy="0 0 0"/>
      <mass value="2.16"/>
      <inertia ixx="0.00539427" ixy="1.095e-05" ixz="1.635e-06"
               iyy="0.0048979" iyz="0.000793" izz="0.00311573"/>
    </inertial>
    <visual name="column">
      <origin xyz="0 0 -0.0635" rpy="0 0 0"/>
      <geometry><cylinder radius="0.058" length="0.107"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="shoulder_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.058" length="0.12"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="joint2_cap">
      <origin xyz="0 0.064 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.01"/></geometry>
      <material name="xarm_cap"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="link_base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.267" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="50" velocity="3.14"/>
  </joint>

  <!-- link2: the upper arm, from the shoulder (its z is the shoulder axis)   -->
  <!-- to the elbow 0.2895 away at (0.0535, -0.2845, 0).                       -->
  <link name="link2">
    <inertial>
      <origin xyz="0.03531 -0.21398 0.03386" rpy="0 0 0"/>
      <mass value="1.71"/>
      <!-- UFACTORY's tensor plus 2.0e-4 on its two smaller principal moments
           (see README.md): the published one breaks the triangle inequality. -->
      <inertia ixx="0.02494967" ixy="-0.00426500" ixz="-0.00058874"
               iyy="0.00504085" iyz="0.00454099" izz="0.02401063"/>
    </inertial>
    <visual name="upper_arm">
      <origin xyz="0.02675 -0.14225 0" rpy="1.5707963267948966 0 0.18594"/>
      <geometry><cylinder radius="0.048" length="0.2895"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="elbow_housing">
      <origin xyz="0.0535 -0.2845 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="joint3_cap">
      <origin xyz="0.0535 -0.2845 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01"/></geometry>
      <material name="xarm_cap"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.059" upper="2.0944" effort="50" velocity="3.14"/>
  </joint>

  <!-- link3: the forearm, from the elbow (its z is the elbow axis) to the    -->
  <!-- wrist at (0.0775, 0.3425, 0), where joint 4 rolls about the forearm.   -->
  <link name="link3">
    <inertial>
      <origin xyz="0.06781 0.10749 0.01457" rpy="0 0 0"/>
      <mass value="1.384"/>
      <!-- UFACTORY's tensor plus 5.0e-4 on its two smaller principal moments
           (see README.md). -->
      <inertia ixx="0.00566668" ixy="0.00126725" ixz="-0.00072758"
               iyy="0.00362945" iyz="-0.00154751" izz="0.00533288"/>
    </inertial>
    <visual name="forearm">
      <origin xyz="0.03875 0.17125 0" rpy="-1.5707963267948966 0 -0.22254"/>
      <geometry><cylinder radius="0.043" length="0.3512"/></geometry>
      <material name="xarm_shell"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0535 -0.2845 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.927" upper="0.19198" effort="32" velocity="3.14"/>
  </joint>

  <!-- link4: the wrist roll piece; its z is the forearm axis, joint 5 turns  -->
  <!-- about its -y at its origin.                                             -->
  <link name="link4">
    <inertial>
      <origin xyz="-0.00021 0.02578 -0.02538" rpy="0 0 0"/>
      <mass value="1.115"/>
      <inertia ixx="0.00439263" ixy="5.028e-05" ixz="1.374e-05"
               iyy="0.0040077" iyz="0.00045338" izz="0.00110321"/>
    </inertial>
    <visual name="joint4_cap">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.012"/></geometry>
      <material name="xarm_cap"/>
    </visual>
    <visual name="wrist_root">
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.043" length="0.06"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="wrist_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="xarm_shell"/>
    </visual>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0775 0.3425 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="32" velocity="3.14"/>
  </joint>

  <!-- link5: the wrist offset piece from joint 5 (its z) to the joint 6 axis -->
  <!-- at (0.076, 0.097, 0), which points along its +y.                        -->
  <link name="link5">
    <inertial>
      <origin xyz="0.05428 0.01781 0.00543" rpy="0 0 0"/>
      <mass value="1.275"/>
      <inertia ixx="0.001202758" ixy="0.000492428" ixz="-0.00039147"
               iyy="0.0022876" iyz="-0.0001235" izz="0.0026866"/>
    </inertial>
    <visual name="joint5_cap">
      <origin xyz="0 0 0.053" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01"/></geometry>
      <material name="xarm_cap"/>
    </visual>
    <visual name="wrist_offset">
      <origin xyz="0.038 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.076"/></geometry>
      <material name="xarm_shell"/>
    </visual>
    <visual name="joint6_housing">
      <origin xyz="0.076 0.035 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
      <material name="xarm_shell"/>
    </visual>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.69297" upper="3.141592653589793" effort="32" velocity="3.14"/>
  </joint>

  <!-- link6: the flange; +z points out of the tool.                           -->
  <link name="link6">
    <inertial>
      <origin xyz="0 0.00064 -0.00952" rpy="0 0 0"/>
      <mass value="0.1096"/>
      <inertia ixx="4.5293e-05" ixy="0" ixz="0" iyy="4.8111e-05" iyz="0" izz="7.9715e-05"/>
    </inertial>
    <visual name="joint6_cap">
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.012"/></geometry>
      <material name="xarm_cap"/>
    </visual>
    <visual name="flange">
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.008"/></geometry>
      <material name="xarm_flange"/>
    </visual>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.076 0.097 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="20" velocity="3.14"/>
  </joint>

  <!-- ===================================================================== -->
  <!-- xarm_gripper_base_link: the gripper on the flange. The fingers slide   -->
  <!-- along +-y; +z points out of the gripper. Its mass lumps the gripper    -->
  <!-- body and its four knuckle links (0.54156 + 2 x (0.033618 + 0.023013)). -->
  <!-- ===================================================================== -->
  <link name="xarm_gripper_base_link">
    <inertial>
      <origin xyz="-0.00065 -0.00185 0.048" rpy="0 0 0"/>
      <mass value="0.6548"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.00045" iyz="0" izz="0.00035"/>
    </inertial>
    <visual name="gripper_body">
      <origin xyz="0 0 0.0525" rpy="0 0 0"/>
      <geometry><box size="0.07 0.13 0.105"/></geometry>
      <material name="xarm_gripper_white"/>
    </visual>
    <visual name="gripper_adapter">
      <origin xyz="0 0 0.003" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.006"/></geometry>
      <material name="xarm_cap"/>
    </visual>
    <visual name="camera_bracket">
      <origin xyz="0.0425 0 0.083" rpy="0 0 0"/>
      <geometry><box size="0.015 0.024 0.017"/></geometry>
      <material name="wrist_camera_black"/>
    </visual>
    <collision name="gripper_body">
      <origin xyz="0 0 0.0525" rpy="0 0 0"/>
      <geometry><box size="0.07 0.13 0.105"/></geometry>
    </collision>
  </link>

  <joint name="gripper_fix" type="fixed">
    <parent link="link6"/>
    <child link="xarm_gripper_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Fingers: each finger frame is 0.127 along the gripper's z and slides   -->
  <!-- outwards by its joint value, so the gap between the pads is            -->
  <!-- q_left + q_right (0-85 mm: the xArm Gripper's stroke). A pad's inner   -->
  <!-- face lies on the finger frame's y = 0 plane; pad centres are 0.045     -->
  <!-- along z, the height of link_tcp. Each finger carries one finger's     -->
  <!-- mass (0.048304).                                                        -->
  <link name="left_finger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.048304"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="3.0e-06"/>
    </inertial>
    <visual name="finger_body">
      <origin xyz="0 0.014 0.008" rpy="0 0 0"/>
      <geometry><box size="0.022 0.016 0.06"/></geometry>
      <material name="xarm_finger_black"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
      <material name="xarm_pad_rubber"/>
    </visual>
    <collision name="finger_pad">
      <origin xyz="0 0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
    </collision>
  </link>

  <joint name="left_finger_joint" type="prismatic">
    <parent link="xarm_gripper_base_link"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.127" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0425" effort="20" velocity="0.2"/>
  </joint>

  <link name="right_finger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.048304"/>
      <inertia ixx="1.6e-05" ixy="0" ixz="0" iyy="1.6e-05" iyz="0" izz="3.0e-06"/>
    </inertial>
    <visual name="finger_body">
      <origin xyz="0 -0.014 0.008" rpy="0 0 0"/>
      <geometry><box size="0.022 0.016 0.06"/></geometry>
      <material name="xarm_finger_black"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 -0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
      <material name="xarm_pad_rubber"/>
    </visual>
    <collision name="finger_pad">
      <origin xyz="0 -0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
    </collision>
  </link>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="xarm_gripper_base_link"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.127" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0425" effort="20" velocity="0.2"/>
    <mimic joint="left_finger_joint" multiplier="1" offset="0"/>
  </joint>

  <!-- link_tcp: the tool centre point between the fingertips, 0.172 along   -->
  <!-- the gripper's z (UFACTORY's TCP offset of the xArm Gripper).           -->
  <link name="link_tcp"/>

  <joint name="joint_tcp" type="fixed">
    <parent link="xarm_gripper_base_link"/>
    <child link="link_tcp"/>
    <origin xyz="0 0 0.172" rpy="0 0 0"/>
  </joint>

  <!-- wrist_camera: the optical frame of the wrist camera, OpenCV convention -->
  <!-- (+z optical axis, +x image-right, +y image-down), on the gripper's +x  -->
  <!-- side, 0.05 off its axis and 0.10 out from the flange; rpy as the       -->
  <!-- Panda's: image-right is the finger travel (+y) and the optical axis is -->
  <!-- the gripper's +z tilted 15 deg towards the gripper axis.               -->
  <link name="wrist_camera">
    <visual name="camera_housing">
      <origin xyz="0 0 -0.0135" rpy="0 0 0"/>
      <geometry><box size="0.042 0.03 0.022"/></geometry>
      <material name="wrist_camera_black"/>
    </visual>
    <visual name="camera_lens">
      <origin xyz="0 0 -0.0015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.002"/></geometry>
      <material name="wrist_camera_glass"/>
    </visual>
  </link>

  <joint name="wrist_camera_joint" type="fixed">
    <parent link="xarm_gripper_base_link"/>
    <child link="wrist_camera"/>
    <origin xyz="0.05 0 0.10" rpy="-0.2617993877991494 0 1.5707963267948966"/>
  </joint>

</robot>
