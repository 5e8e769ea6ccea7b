<?xml version='1.0' encoding='UTF-8'?>
<robot name="humanbody_dumas_mean_male">
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.009379400299 0.2212594627 -0.0005996877355" rpy="0.0 0.0 0.0"/>
      <mass value="47.55"/>
      <inertia ixx="2.56794743" ixy="0.2395483255" ixz="0.0006837919253" iyy="0.7175038852" iyz="-0.01003948274" izz="2.369784788"/>
    </inertial>
    <visual name="pelvis_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1552317386 0.4744449167 0.2193995299"/>
      </geometry>
      <origin xyz="-0.009379400299 0.2212594627 -0.0005996877355" rpy="0.005969250964 0.002580792908 0.1266865389"/>
      <material name="pelvis_colour"/>
    </visual>
  </link>
  <link name="right_hip_link1"/>
  <link name="right_hip_link2"/>
  <link name="right_thigh">
    <inertial>
      <origin xyz="-0.017712 -0.185328 0.014256" rpy="0.0 0.0 0.0"/>
      <mass value="9.225"/>
      <inertia ixx="0.1447870982" ixy="0.00843587136" ixz="-0.00068864256" iyy="0.038736144" iyz="-0.00843587136" izz="0.154944576"/>
    </inertial>
    <visual name="right_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.113950783 0.2672341451 0.0855968852"/>
      </geometry>
      <origin xyz="-0.017712 -0.185328 0.014256" rpy="0.07162579658 -0.1302048716 0.06867876777"/>
      <material name="right_thigh_colour"/>
    </visual>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="-0.020784 -0.17753 0.003031" rpy="0.0 0.0 0.0"/>
      <mass value="3.6"/>
      <inertia ixx="0.05291689536" ixy="-0.00107993664" ixz="-0.00026998416" iyy="0.006749604" iyz="0.001687401" izz="0.05291689536"/>
    </inertial>
    <visual name="right_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.07111519806 0.2625420861 0.06478575946"/>
      </geometry>
      <origin xyz="-0.020784 -0.17753 0.003031" rpy="-0.04992159408 -0.755836311 0.01112428565"/>
      <material name="right_shank_colour"/>
    </visual>
  </link>
  <link name="right_ankle_link"/>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.069906 -0.02771174104 0.004734669323" rpy="0.0 0.0 0.0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0008447133192" ixy="0.0005043846059" ixz="-0.0002111783298" iyy="0.004190406362" iyz="0.0" izz="0.004021114644"/>
    </inertial>
    <visual name="right_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1447442556 0.0379539114 0.05258143719"/>
      </geometry>
      <origin xyz="0.069906 -0.02771174104 0.004734669323" rpy="-0.1305005579 -0.06392189128 -0.1458598253"/>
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
      <origin xyz="-0.017712 -0.185328 -0.014256" rpy="0.0 0.0 0.0"/>
      <mass value="9.225"/>
      <inertia ixx="0.1447870982" ixy="0.00843587136" ixz="0.00068864256" iyy="0.038736144" iyz="0.00843587136" izz="0.154944576"/>
    </inertial>
    <visual name="left_thigh_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.113950783 0.2672341451 0.0855968852"/>
      </geometry>
      <origin xyz="-0.017712 -0.185328 -0.014256" rpy="-0.07162579658 0.1302048716 0.06867876777"/>
      <material name="left_thigh_colour"/>
    </visual>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="-0.020784 -0.17753 -0.003031" rpy="0.0 0.0 0.0"/>
      <mass value="3.6"/>
      <inertia ixx="0.05291689536" ixy="-0.00107993664" ixz="0.00026998416" iyy="0.006749604" iyz="-0.001687401" izz="0.05291689536"/>
    </inertial>
    <visual name="left_shank_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.07111519806 0.2625420861 0.06478575946"/>
      </geometry>
      <origin xyz="-0.020784 -0.17753 -0.003031" rpy="0.04992159408 0.755836311 0.01112428565"/>
      <material name="left_shank_colour"/>
    </visual>
  </link>
  <link name="left_ankle_link"/>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.069906 -0.02771174104 -0.004734669323" rpy="0.0 0.0 0.0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0008447133192" ixy="0.0005043846059" ixz="0.0002111783298" iyy="0.004190406362" iyz="0.0" izz="0.004021114644"/>
    </inertial>
    <visual name="left_foot_ellipsoid">
      <geometry>
        <mesh filename="meshes/unit_sphere.obj" scale="0.1447442556 0.0379539114 0.05258143719"/>
      </geometry>
      <origin xyz="0.069906 -0.02771174104 -0.004734669323" rpy="0.1305005579 0.06392189128 -0.1458598253"/>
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
    <origin xyz="0.0 -0.094 0.08064" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="0.0 -0.432 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0.0 -0.433 0.0" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="-0.06726 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_1_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_1"/>
    <origin xyz="0.0295944 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_2_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_2"/>
    <origin xyz="0.1264488 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="right_sole_3_toe_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole_3_toe"/>
    <origin xyz="0.20178 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_link1"/>
    <origin xyz="0.0 -0.094 -0.08064" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="0.0 -0.432 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="500.0" velocity="30.0" lower="-2.35619449" upper="0.1745329252"/>
  </joint>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0.0 -0.433 0.0" rpy="0.0 0.0 0.0"/>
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
    <origin xyz="-0.06726 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_1_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_1"/>
    <origin xyz="0.0295944 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_2_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_2"/>
    <origin xyz="0.1264488 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="left_sole_3_toe_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole_3_toe"/>
    <origin xyz="0.20178 -0.06903 0.0" rpy="0.0 0.0 0.0"/>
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
