<?xml version='1.0' encoding='UTF-8'?>
<robot name="humanbody_dumas_mean_female">
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.006459804885 0.195666716 -0.001259175626" rpy="0.0 0.0 0.0"/>
      <mass value="35.88"/>
      <inertia ixx="1.687030263" ixy="0.1837026633" ixz="0.008351847325" iyy="0.4933384212" iyz="-0.005849154405" izz="1.544462204"/>
    </inertial>
    <visual name="pelvis_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1433366187 0.4411829811 0.2105851745"/>
      </geometry>
      <origin xyz="-0.006459804885 0.195666716 -0.001259175626" rpy="0.00651939088 -0.04331487589 0.1490499009"/>
      <material name="pelvis_colour"/>
    </visual>
  </link>
  <link name="right_hip_link1"/>
  <link name="right_hip_link2"/>
  <link name="right_thigh">
    <inertial>
      <origin xyz="-0.029183 -0.142883 0.003411" rpy="0.0 0.0 0.0"/>
      <mass value="8.76"/>
      <inertia ixx="0.1209221649" ixy="0.006165646284" ixz="-0.000503318064" iyy="0.04542445528" iyz="-0.006165646284" izz="0.1288494244"/>
    </inertial>
    <visual name="right_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1225212945 0.2426024072 0.1018727192"/>
      </geometry>
      <origin xyz="-0.029183 -0.142883 0.003411" rpy="0.07280263125 -0.1237747938 0.07100719304"/>
      <material name="right_thigh_colour"/>
    </visual>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="-0.019012 -0.156752 0.012028" rpy="0.0 0.0 0.0"/>
      <mass value="2.7"/>
      <inertia ixx="0.03186715392" ixy="0.00016258752" ixz="4.064688e-05" iyy="0.004064688" iyz="0.00146328768" izz="0.03186715392"/>
    </inertial>
    <visual name="right_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.06169733035 0.2353584099 0.059805571"/>
      </geometry>
      <origin xyz="-0.019012 -0.156752 0.012028" rpy="-0.05840459384 0.4561392283 -0.01999488625"/>
      <material name="right_shank_colour"/>
    </visual>
  </link>
  <link name="right_ankle_link"/>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.04455 -0.03603651832 0.006414267016" rpy="0.0 0.0 0.0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0004700482333" ixy="-0.0001836125911" ixz="6.610053281e-05" iyy="0.002122561554" iyz="-2.040139902e-05" izz="0.002040139902"/>
    </inertial>
    <visual name="right_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1248002687 0.03726153723 0.04836935474"/>
      </geometry>
      <origin xyz="0.04455 -0.03603651832 0.006414267016" rpy="-0.2511192194 0.03984476471 0.1086879991"/>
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
      <origin xyz="-0.029183 -0.142883 -0.003411" rpy="0.0 0.0 0.0"/>
      <mass value="8.76"/>
      <inertia ixx="0.1209221649" ixy="0.006165646284" ixz="0.000503318064" iyy="0.04542445528" iyz="0.006165646284" izz="0.1288494244"/>
    </inertial>
    <visual name="left_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1225212945 0.2426024072 0.1018727192"/>
      </geometry>
      <origin xyz="-0.029183 -0.142883 -0.003411" rpy="-0.07280263125 0.1237747938 0.07100719304"/>
      <material name="left_thigh_colour"/>
    </visual>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="-0.019012 -0.156752 -0.012028" rpy="0.0 0.0 0.0"/>
      <mass value="2.7"/>
      <inertia ixx="0.03186715392" ixy="0.00016258752" ixz="-4.064688e-05" iyy="0.004064688" iyz="-0.00146328768" izz="0.03186715392"/>
    </inertial>
    <visual name="left_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.06169733035 0.2353584099 0.059805571"/>
      </geometry>
      <origin xyz="-0.019012 -0.156752 -0.012028" rpy="0.05840459384 -0.4561392283 -0.01999488625"/>
      <material name="left_shank_colour"/>
    </visual>
  </link>
  <link name="left_ankle_link"/>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.04455 -0.03603651832 -0.006414267016" rpy="0.0 0.0 0.0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0004700482333" ixy="-0.0001836125911" ixz="-6.610053281e-05" iyy="0.002122561554" iyz="2.040139902e-05" izz="0.002040139902"/>
    </inertial>
    <visual name="left_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1248002687 0.03726153723 0.04836935474"/>
      </geometry>
      <origin xyz="0.04455 -0.03603651832 -0.006414267016" rpy="0.2511192194 -0.03984476471 0.1086879991"/>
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
    <origin xyz="0.0 -0.107 0.08568" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="0.0 -0.379 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0.0 -0.388 0.0" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="-0.06118 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_1_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_1"/>
    <origin xyz="0.0269192 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_2_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_2"/>
    <origin xyz="0.1150184 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_3_toe_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_3_toe"/>
    <origin xyz="0.18354 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_link1"/>
    <origin xyz="0.0 -0.107 -0.08568" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="0.0 -0.379 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0.0 -0.388 0.0" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="-0.06118 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_1_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_1"/>
    <origin xyz="0.0269192 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_2_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_2"/>
    <origin xyz="0.1150184 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_3_toe_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_3_toe"/>
    <origin xyz="0.18354 -0.06279 0.0" rpy="0.0 0.0 0.0"/>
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
