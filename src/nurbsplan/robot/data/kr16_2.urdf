<?xml version="1.0"?>
<!-- KUKA KR 16-2 for nurbsplan, written by the nurbsplan project.
     Kinematics (joint origins, axes, position and velocity limits): from the numbers of the
     ros-industrial model kuka_kr16_support/urdf/kr16_2.urdf as listed in shared/kr16-2.md.
     All frames are aligned with the base at the zero pose (KUKA style, not Denavit-Hartenberg).
     INERTIALS ARE AN ESTIMATE, NOT IDENTIFIED DATA: KUKA publishes none. Link masses split the
     235 kg robot mass as 40/20/15/10/10/5 % (the ARTE toolbox split); each centre of mass lies on
     its link geometry; each inertia is that of a solid cylinder (or box) of the link length and
     a plausible cross-section, about the centre of mass. See docs/robot-model.md.
     Effort limits are not published either; they are left at 0 (unused by nurbsplan). -->
<robot name="kuka_kr16_2">
  <link name="base_link"/>
  <link name="link_1">
    <!-- estimate: 94.0 kg, solid cylinder r=0.22 m, length 0.5 m along z -->
    <inertial>
      <origin xyz="0.1 0.0 -0.15" rpy="0 0 0"/>
      <mass value="94.0"/>
      <inertia ixx="3.09573" ixy="0" ixz="0" iyy="3.09573" iyz="0" izz="2.2748"/>
    </inertial>
  </link>
  <link name="link_2">
    <!-- estimate: 47.0 kg, solid cylinder r=0.1 m, length 0.68 m along x -->
    <inertial>
      <origin xyz="0.34 0.0 0.0" rpy="0 0 0"/>
      <mass value="47.0"/>
      <inertia ixx="0.235" ixy="0" ixz="0" iyy="1.92857" iyz="0" izz="1.92857"/>
    </inertial>
  </link>
  <link name="link_3">
    <!-- estimate: 35.25 kg, solid cylinder r=0.08 m, length 0.67 m along x -->
    <inertial>
      <origin xyz="0.335 0.0 -0.0175" rpy="0 0 0"/>
      <mass value="35.25"/>
      <inertia ixx="0.1128" ixy="0" ixz="0" iyy="1.37504" iyz="0" izz="1.37504"/>
    </inertial>
  </link>
  <link name="link_4">
    <!-- estimate: 23.5 kg, solid cylinder r=0.07 m, length 0.3 m along x -->
    <inertial>
      <origin xyz="-0.15 0.0 0.0" rpy="0 0 0"/>
      <mass value="23.5"/>
      <inertia ixx="0.057575" ixy="0" ixz="0" iyy="0.205038" iyz="0" izz="0.205038"/>
    </inertial>
  </link>
  <link name="link_5">
    <!-- estimate: 23.5 kg, solid box 0.12x0.12x0.12 m -->
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0 0 0"/>
      <mass value="23.5"/>
      <inertia ixx="0.0564" ixy="0" ixz="0" iyy="0.0564" iyz="0" izz="0.0564"/>
    </inertial>
  </link>
  <link name="link_6">
    <!-- estimate: 11.75 kg, solid cylinder r=0.05 m, length 0.158 m along x -->
    <inertial>
      <origin xyz="0.079 0.0 0.0" rpy="0 0 0"/>
      <mass value="11.75"/>
      <inertia ixx="0.0146875" ixy="0" ixz="0" iyy="0.0317877" iyz="0" izz="0.0317877"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <joint name="joint_a1" type="revolute">
    <origin xyz="0 0 0.675" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.22885911619" upper="3.22885911619" effort="0" velocity="2.72271363311"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70526034059" upper="0.610865238198" effort="0" velocity="2.72271363311"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <origin xyz="0.68 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26892802759" upper="2.68780704807" effort="0" velocity="2.72271363311"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <origin xyz="0.67 0 -0.035" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.10865238198" upper="6.10865238198" effort="0" velocity="5.75958653158"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26892802759" upper="2.26892802759" effort="0" velocity="5.75958653158"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.10865238198" upper="6.10865238198" effort="0" velocity="10.7337748998"/>
  </joint>
  <joint name="joint_a6-tool0" type="fixed">
    <origin xyz="0.158 0 0" rpy="0 1.5707963267948966 0"/>
    <parent link="link_6"/>
    <child link="tool0"/>
  </joint>
</robot>
