<?xml version="1.0" encoding="utf-8"?>
<!--
  Franka Emika Panda arm with the Franka Hand and a wrist camera, for wiser.

  Written for this project from published facts (see README.md beside this
  file): the kinematics are Franka's modified-DH parameters laid out as joint
  origins the way franka_description does, so every link frame here is the
  frame Franka documents. Limits are Franka's published Panda limits. Masses and
  inertias are Franka's published values (franka_description, robots/fer); the
  fixed base link0 carries the identified values of Gaz et al. 2019.

  Geometry is primitives only (no meshes): white shells, dark joint rings,
  dark hand and fingers. Collision geometry exists only on the hand and the
  finger pads; the simulator handles all other contact itself.

  Units: metres, radians, kilograms, kg m^2.
-->
<robot name="panda">

  <material name="panda_white">
    <color rgba="0.95 0.95 0.95 1"/>
  </material>
  <material name="panda_joint_ring">
    <color rgba="0.18 0.18 0.19 1"/>
  </material>
  <material name="panda_flange">
    <color rgba="0.45 0.45 0.47 1"/>
  </material>
  <material name="panda_hand_white">
    <color rgba="0.90 0.90 0.91 1"/>
  </material>
  <material name="panda_finger_black">
    <color rgba="0.40 0.40 0.42 1"/>
  </material>
  <material name="panda_pad_rubber">
    <color rgba="0.07 0.07 0.07 1"/>
  </material>
  <material name="wrist_camera_black">
    <color rgba="0.10 0.10 0.11 1"/>
  </material>
  <material name="wrist_camera_glass">
    <color rgba="0.05 0.07 0.12 1"/>
  </material>

  <!-- ===================================================================== -->
  <!-- panda_link0: the base, on the floor. z up, +x forward. A rounded block  -->
  <!-- 0.21 m long that extends backwards (-x) from the joint 1 axis.          -->
  <!-- ===================================================================== -->
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015"
               iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual name="base_front">
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="base_rear">
      <origin xyz="-0.07 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="base_middle">
      <origin xyz="-0.035 0 0.065" rpy="0 0 0"/>
      <geometry><box size="0.07 0.14 0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="base_connector">
      <origin xyz="-0.14 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.02 0.06 0.05"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="joint1_ring">
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.066" length="0.02"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
  </link>

  <!-- panda_link1: the column from the base up to the shoulder. Its frame is  -->
  <!-- at the shoulder, 0.333 above the floor; joint 2 turns about its +y.     -->
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.00033 -0.02204 -0.04762" rpy="0 0 0"/>
      <mass value="2.7907"/>
      <inertia ixx="0.01564782655" ixy="0.00000531236" ixz="-0.00003676721"
               iyy="0.01439883526" iyz="-0.00248480843" izz="0.00500443991"/>
    </inertial>
    <visual name="column">
      <origin xyz="0 0 -0.0915" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.183"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="shoulder_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.063" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint2_ring_pos_y">
      <origin xyz="0 0.071 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.012"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="joint2_ring_neg_y">
      <origin xyz="0 -0.071 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.012"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
  </link>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <!-- panda_link2: the lower upper arm. It rises along its -y axis from the   -->
  <!-- shoulder towards joint 3 (0.316 away along -y).                         -->
  <link name="panda_link2">
    <inertial>
      <origin xyz="0.00038 -0.09211 0.01908" rpy="0 0 0"/>
      <mass value="2.5420"/>
      <inertia ixx="0.01662427728" ixy="0.00003086077" ixz="0.00000835940"
               iyy="0.00462501261" iyz="0.00355899830" izz="0.01545124526"/>
    </inertial>
    <visual name="upper_arm_lower">
      <origin xyz="0 -0.095 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.19"/></geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>

  <!-- panda_link3: the upper upper arm and the elbow. Its frame sits at the   -->
  <!-- elbow height on the upper-arm axis (+z along the arm); the elbow axis   -->
  <!-- (joint 4) is 0.0825 away along +x, parallel to y. The top is a rounded  -->
  <!-- slab that joins the arm axis to the elbow housing.                      -->
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.05152 0.01696 -0.02971" rpy="0 0 0"/>
      <mass value="2.2513"/>
      <inertia ixx="0.00631741992" ixy="0.00097309955" ixz="0.00292525834"
               iyy="0.00866285493" iyz="0.00093469224" izz="0.00657804051"/>
    </inertial>
    <visual name="joint3_ring">
      <origin xyz="0 0 -0.116" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.02"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="upper_arm_upper">
      <origin xyz="0 0 -0.053" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.106"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_slab_round">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_slab">
      <origin xyz="0.04125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0825 0.12 0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_housing">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint4_ring_pos_y">
      <origin xyz="0.0825 0.066 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.047" length="0.012"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="joint4_ring_neg_y">
      <origin xyz="0.0825 -0.066 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.047" length="0.012"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>

  <!-- panda_link4: the elbow piece on the forearm side. Its frame is on the   -->
  <!-- elbow axis (z); the forearm axis runs along +y at x = -0.0825. It       -->
  <!-- mirrors link3's slab, so the elbow reads as a V around the housing.     -->
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05113 0.05825 0.01698" rpy="0 0 0"/>
      <mass value="2.2037"/>
      <!-- Franka's published tensor for this link breaks the triangle
           inequality (principal moments 3.680e-3, 7.956e-3, 12.737e-3). This
           is it plus 1.0e-3 on the two principal moments other than the
           largest: same principal axes and largest moment, now physical. -->
      <inertia ixx="0.00853191009" ixy="-0.00311719740" ixz="0.00121596433"
               iyy="0.00724798068" iyz="-0.00148533568" izz="0.01059219542"/>
    </inertial>
    <visual name="elbow_slab">
      <origin xyz="-0.04125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0825 0.12 0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_slab_round">
      <origin xyz="-0.0825 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="forearm_root">
      <origin xyz="-0.0825 0.0575 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.115"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint5_ring">
      <origin xyz="-0.0825 0.125 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.062" length="0.02"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>

  <!-- panda_link5: the forearm. Its frame is at the wrist, on the forearm     -->
  <!-- axis (z, the forearm lies along -z); joint 6 turns about its -y.        -->
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.00005 0.03730 -0.09280" rpy="0 0 0"/>
      <mass value="2.2855"/>
      <inertia ixx="0.02297014781" ixy="-0.00000949345" ixz="-0.00002063156"
               iyy="0.02095060919" iyz="0.00382345782" izz="0.00430606551"/>
    </inertial>
    <visual name="forearm">
      <origin xyz="0 0 -0.1245" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.249"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="wrist_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.11"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint6_ring_pos_y">
      <origin xyz="0 0.06 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.043" length="0.01"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="joint6_ring_neg_y">
      <origin xyz="0 -0.06 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.043" length="0.01"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <!-- panda_link6: the wrist block from the joint 6 axis (z) to the joint 7   -->
  <!-- housing 0.088 along +x, whose axis points along -y.                     -->
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.06572 -0.00371 0.00153" rpy="0 0 0"/>
      <mass value="1.353"/>
      <inertia ixx="0.00087964522" ixy="-0.00021487814" ixz="-0.00011911662"
               iyy="0.00277796968" iyz="0.00001274322" izz="0.00286701969"/>
    </inertial>
    <visual name="wrist_block">
      <origin xyz="0.044 0.0175 0" rpy="0 0 0"/>
      <geometry><box size="0.088 0.055 0.09"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint7_housing">
      <origin xyz="0.088 0.0175 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.055"/></geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>

  <!-- panda_link7: the last link, a short cylinder along z ending in the      -->
  <!-- flange 0.107 below joint 7.                                             -->
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.00089 -0.00044 0.05491" rpy="0 0 0"/>
      <mass value="0.35973"/>
      <inertia ixx="0.00019541063" ixy="0.00000165231" ixz="0.00000148826"
               iyy="0.00019210361" iyz="-0.00000131132" izz="0.00017936256"/>
    </inertial>
    <visual name="joint7_ring">
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.047" length="0.015"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="link7_body">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.07"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="flange">
      <origin xyz="0 0 0.101" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.012"/></geometry>
      <material name="panda_flange"/>
    </visual>
  </link>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>

  <!-- panda_link8: the flange frame, 0.107 along link7's z. -->
  <link name="panda_link8"/>

  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

  <!-- ===================================================================== -->
  <!-- panda_hand: the Franka Hand, its frame on the flange turned -45 deg    -->
  <!-- about z. The fingers slide along +-y; +z points out of the hand.       -->
  <!-- ===================================================================== -->
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <visual name="hand_adapter">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.01"/></geometry>
      <material name="panda_joint_ring"/>
    </visual>
    <visual name="hand_body">
      <origin xyz="0 0 0.038" rpy="0 0 0"/>
      <geometry><box size="0.06 0.15 0.056"/></geometry>
      <material name="panda_hand_white"/>
    </visual>
    <visual name="hand_end_pos_y">
      <origin xyz="0 0.075 0.038" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.028" length="0.06"/></geometry>
      <material name="panda_hand_white"/>
    </visual>
    <visual name="hand_end_neg_y">
      <origin xyz="0 -0.075 0.038" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.028" length="0.06"/></geometry>
      <material name="panda_hand_white"/>
    </visual>
    <visual name="camera_bracket">
      <origin xyz="0.037 0 0.0265" rpy="0 0 0"/>
      <geometry><box size="0.018 0.024 0.017"/></geometry>
      <material name="wrist_camera_black"/>
    </visual>
    <collision name="hand_body">
      <origin xyz="0 0 0.038" rpy="0 0 0"/>
      <geometry><box size="0.06 0.206 0.056"/></geometry>
    </collision>
  </link>

  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <!-- Fingers: each finger frame is 0.0584 along the hand's z and slides     -->
  <!-- outwards by its joint value, so the gap between the pads is            -->
  <!-- q_finger1 + q_finger2. A pad's inner face lies on the finger frame's   -->
  <!-- y = 0 plane (the hand's y = 0 plane when closed); pad centres are      -->
  <!-- 0.045 along z, the height of panda_hand_tcp.                           -->
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual name="finger_body">
      <origin xyz="0 0.014 0.019" rpy="0 0 0"/>
      <geometry><box size="0.02 0.016 0.038"/></geometry>
      <material name="panda_finger_black"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
      <material name="panda_pad_rubber"/>
    </visual>
    <collision name="finger_pad">
      <origin xyz="0 0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>

  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual name="finger_body">
      <origin xyz="0 -0.014 0.019" rpy="0 0 0"/>
      <geometry><box size="0.02 0.016 0.038"/></geometry>
      <material name="panda_finger_black"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 -0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
      <material name="panda_pad_rubber"/>
    </visual>
    <collision name="finger_pad">
      <origin xyz="0 -0.006 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.018"/></geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>

  <!-- panda_hand_tcp: the tool centre point between the fingertips, 0.1034   -->
  <!-- along the hand's z (Franka's default end effector frame).              -->
  <link name="panda_hand_tcp"/>

  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>

  <!-- panda_wrist_camera: the optical frame of the wrist camera, OpenCV      -->
  <!-- convention (+z optical axis, +x image-right, +y image-down). Mounted   -->
  <!-- on the hand's +x side, 0.052 off the hand axis and 0.045 down from     -->
  <!-- the flange. rpy = Rz(90 deg) * Rx(-15 deg): image-right is the hand's  -->
  <!-- +y (the finger travel), image-down points at the hand axis, and the    -->
  <!-- optical axis is the hand's +z tilted 15 deg towards the hand axis, so  -->
  <!-- the fingertips sit in the lower half of the image and the area under   -->
  <!-- the gripper near its centre. The housing lies behind the lens (z < 0). -->
  <link name="panda_wrist_camera">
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

  <joint name="panda_wrist_camera_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_wrist_camera"/>
    <origin xyz="0.052 0 0.045" rpy="-0.2617993877991494 0 1.5707963267948966"/>
  </joint>

</robot>
