<?xml version="1.0"?>
<!-- binpick's own 6-DoF arm: a small industrial arm with the public datasheet figures of a
     Yaskawa Motoman MH5 (wrist-point reach 706 mm = 88 + 310 + sqrt(305^2 + 40^2); L axis 330 mm
     above the floor; B axis to flange 86.5 mm; joint ranges S +-170, L -65/+150, U -136/+255,
     R +-190, B +-125, T +-360 deg). Link geometry is deliberately simple (boxes and cylinders) and
     slightly generous. At q = 0 the upper arm is vertical and the forearm points along +x.
     tool0 is the flange: z out of the flange; planning mounts the gripper frame G on it. -->
<robot name="binpick_arm">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.20"/></geometry>
    </collision>
  </link>
  <link name="link_1_s">
    <collision>
      <origin xyz="0.03 0 0.065" rpy="0 0 0"/>
      <geometry><box size="0.20 0.17 0.13"/></geometry>
    </collision>
  </link>
  <link name="link_2_l">
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><box size="0.09 0.11 0.40"/></geometry>
    </collision>
  </link>
  <link name="link_3_u">
    <collision>
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.15 0.12 0.13"/></geometry>
    </collision>
  </link>
  <link name="link_4_r">
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.20"/></geometry>
    </collision>
  </link>
  <link name="link_5_b">
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="link_6_t">
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
    </collision>
  </link>
  <link name="tool0"/>

  <joint name="joint_1_s" type="revolute">
    <parent link="base_link"/>
    <child link="link_1_s"/>
    <origin xyz="0 0 0.200" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="100" velocity="3.82"/>
  </joint>
  <joint name="joint_2_l" type="revolute">
    <parent link="link_1_s"/>
    <child link="link_2_l"/>
    <origin xyz="0.088 0 0.130" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.1345" upper="2.6180" effort="100" velocity="3.49"/>
  </joint>
  <joint name="joint_3_u" type="revolute">
    <parent link="link_2_l"/>
    <child link="link_3_u"/>
    <origin xyz="0 0 0.310" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.3736" upper="4.4506" effort="100" velocity="3.84"/>
  </joint>
  <joint name="joint_4_r" type="revolute">
    <parent link="link_3_u"/>
    <child link="link_4_r"/>
    <origin xyz="0.070 0 0.040" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.3161" upper="3.3161" effort="100" velocity="7.16"/>
  </joint>
  <joint name="joint_5_b" type="revolute">
    <parent link="link_4_r"/>
    <child link="link_5_b"/>
    <origin xyz="0.235 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.1817" upper="2.1817" effort="100" velocity="7.16"/>
  </joint>
  <joint name="joint_6_t" type="revolute">
    <parent link="link_5_b"/>
    <child link="link_6_t"/>
    <origin xyz="0.0865 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="10.47"/>
  </joint>
  <joint name="flange_tool0" type="fixed">
    <parent link="link_6_t"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
