<?xml version='1.0' encoding='UTF-8'?>
<robot name="humanbody_winter">
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.006259189827 0.1895901099 -0.001220070793" rpy="0.0 0.0 0.0"/>
      <mass value="33.9066"/>
      <inertia ixx="1.496759856" ixy="0.1629839" ixz="0.007409890664" iyy="0.4376976278" iyz="-0.005189462035" izz="1.370271225"/>
    </inertial>
    <visual name="pelvis_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1388851709 0.4274816463 0.2040452623"/>
      </geometry>
      <origin xyz="-0.006259189827 0.1895901099 -0.001220070793" rpy="0.00651939088 -0.04331487589 0.1490499009"/>
      <material name="pelvis_colour"/>
    </visual>
  </link>
  <link name="right_hip_link1"/>
  <link name="right_hip_link2"/>
  <link name="right_thigh">
    <inertial>
      <origin xyz="-0.024178 -0.118378 0.002826" rpy="0.0 0.0 0.0"/>
      <mass value="8.2782"/>
      <inertia ixx="0.07843657083" ixy="0.003999367295" ixz="-0.0003264789629" iyy="0.0294647264" iyz="-0.003999367295" izz="0.0835786145"/>
    </inertial>
    <visual name="right_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1015084076 0.2009951342 0.08440114464"/>
      </geometry>
      <origin xyz="-0.024178 -0.118378 0.002826" rpy="0.07280263125 -0.1237747938 0.07100719304"/>
      <material name="right_thigh_colour"/>
    </visual>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="-0.0206829 -0.1705284 0.0130851" rpy="0.0 0.0 0.0"/>
      <mass value="2.5515"/>
      <inertia ixx="0.03564038113" ixy="0.0001818386792" ixz="4.545966981e-05" iyy="0.004545966981" iyz="0.001636548113" izz="0.03564038113"/>
    </inertial>
    <visual name="right_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.06711969882 0.2560432598 0.06506167918"/>
      </geometry>
      <origin xyz="-0.0206829 -0.1705284 0.0130851" rpy="-0.05840459384 0.4561392283 -0.01999488625"/>
      <material name="right_shank_colour"/>
    </visual>
  </link>
  <link name="right_ankle_link"/>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.0446558 -0.0361221 0.0064295" rpy="0.0 0.0 0.0"/>
      <mass value="0.567"/>
      <inertia ixx="0.0004463078901" ixy="-0.0001743390196" ixz="6.276204705e-05" iyy="0.002015359066" iyz="-1.937100217e-05" izz="0.001937100217"/>
    </inertial>
    <visual name="right_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1250966518 0.03735002815 0.04848422517"/>
      </geometry>
      <origin xyz="0.0446558 -0.0361221 0.0064295" rpy="-0.2511192194 0.03984476471 0.1086879991"/>
      <material name="right_foot_colour"/>
    </visual>
  </link>
  <link name="right_sole_0_heel"/>
  <link name="right_sole_1"/>
  <link name="right_sole_2"/>
  <link name="right_sole_3_toe"/>
  <link name="left_hip_link1"/>
  <link name="left_hip_link2"/>
  <link name="left_thigh">
    <inertial>
      <origin xyz="-0.024178 -0.118378 -0.002826" rpy="0.0 0.0 0.0"/>
      <mass value="8.2782"/>
      <inertia ixx="0.07843657083" ixy="0.003999367295" ixz="0.0003264789629" iyy="0.0294647264" iyz="0.003999367295" izz="0.0835786145"/>
    </inertial>
    <visual name="left_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1015084076 0.2009951342 0.08440114464"/>
      </geometry>
      <origin xyz="-0.024178 -0.118378 -0.002826" rpy="-0.07280263125 0.1237747938 0.07100719304"/>
      <material name="left_thigh_colour"/>
    </visual>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="-0.0206829 -0.1705284 -0.0130851" rpy="0.0 0.0 0.0"/>
      <mass value="2.5515"/>
      <inertia ixx="0.03564038113" ixy="0.0001818386792" ixz="-4.545966981e-05" iyy="0.004545966981" iyz="-0.001636548113" izz="0.03564038113"/>
    </inertial>
    <visual name="left_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.06711969882 0.2560432598 0.06506167918"/>
      </geometry>
      <origin xyz="-0.0206829 -0.1705284 -0.0130851" rpy="0.05840459384 -0.4561392283 -0.01999488625"/>
      <material name="left_shank_colour"/>
    </visual>
  </link>
  <link name="left_ankle_link"/>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.0446558 -0.0361221 -0.0064295" rpy="0.0 0.0 0.0"/>
      <mass value="0.567"/>
      <inertia ixx="0.0004463078901" ixy="-0.0001743390196" ixz="-6.276204705e-05" iyy="0.002015359066" iyz="1.937100217e-05" izz="0.001937100217"/>
    </inertial>
    <visual name="left_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1250966518 0.03735002815 0.04848422517"/>
      </geometry>
      <origin xyz="0.0446558 -0.0361221 -0.0064295" rpy="0.2511192194 -0.03984476471 0.1086879991"/>
      <material name="left_foot_colour"/>
    </visual>
  </link>
  <link name="left_sole_0_heel"/>
  <link name="left_sole_1"/>
  <link name="left_sole_2"/>
  <link name="left_sole_3_toe"/>
  <joint name="right_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_link1"/>
    <origin xyz="0.0 -0.1036770186 0.08301913043" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.5235987756" upper="2.094395102"/>
  </joint>
  <joint name="right_hip_adduction" type="revolute">
    <parent link="right_hip_link1"/>
    <child link="right_hip_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.7853981634" upper="0.5235987756"/>
  </joint>
  <joint name="right_hip_rotation" type="revolute">
    <parent link="right_hip_link2"/>
    <child link="right_thigh"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.7853981634" upper="0.7853981634"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0.0 -0.314 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0.0 -0.4221 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.872664626" upper="0.3490658504"/>
  </joint>
  <joint name="right_ankle_inversion" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.2617993878" upper="0.6108652382"/>
  </joint>
  <joint name="right_sole_0_heel_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_0_heel"/>
    <origin xyz="-0.0596 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_1_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_1"/>
    <origin xyz="0.01935 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_2_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_2"/>
    <origin xyz="0.0983 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_3_toe_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_3_toe"/>
    <origin xyz="0.1684 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_link1"/>
    <origin xyz="0.0 -0.1036770186 -0.08301913043" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.5235987756" upper="2.094395102"/>
  </joint>
  <joint name="left_hip_adduction" type="revolute">
    <parent link="left_hip_link1"/>
    <child link="left_hip_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.7853981634" upper="0.5235987756"/>
  </joint>
  <joint name="left_hip_rotation" type="revolute">
    <parent link="left_hip_link2"/>
    <child link="left_thigh"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.7853981634" upper="0.7853981634"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0.0 -0.314 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0.0 -0.4221 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.872664626" upper="0.3490658504"/>
  </joint>
  <joint name="left_ankle_inversion" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="500.0" velocity="30.0" lower="-0.2617993878" upper="0.6108652382"/>
  </joint>
  <joint name="left_sole_0_heel_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_0_heel"/>
    <origin xyz="-0.0596 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_1_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_1"/>
    <origin xyz="0.01935 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_2_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_2"/>
    <origin xyz="0.0983 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_3_toe_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_3_toe"/>
    <origin xyz="0.1684 -0.0607 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <material name="pelvis_colour">
    <color rgba="0.55 0.55 0.6 1.0"/>
  </material>
  <material name="right_thigh_colour">
    <color rgba="0.85 0.2 0.2 1.0"/>
  </material>
  <material name="right_shank_colour">
    <color rgba="0.2 0.7 0.25 1.0"/>
  </material>
  <material name="right_foot_colour">
    <color rgba="0.2 0.35 0.9 1.0"/>
  </material>
  <material name="left_thigh_colour">
    <color rgba="0.55 0.1 0.1 1.0"/>
  </material>
  <material name="left_shank_colour">
    <color rgba="0.1 0.4 0.15 1.0"/>
  </material>
  <material name="left_foot_colour">
    <color rgba="0.1 0.18 0.5 1.0"/>
  </material>
</robot>
