<?xml version="1.0"?>
<!--
  Test robot for annsym: an RRPR SCARA arm (shoulder, elbow, vertical quill, tilted wrist)
  with a tool flange, a camera on the forearm and a gripper finger below the tool.
  Invented but realistic numbers (a 0.6 m reach SCARA of about 20 kg), chosen to exercise
  the URDF reader: rpy origins on joints and inertials, products of inertia, a prismatic
  joint, an unaligned wrist axis (0, 0.28, 0.96), a fixed tool frame after the last joint,
  a fixed body off the chain (camera) and a prismatic joint below the tip (finger, locked).
  SI units: m, rad, kg, kg m², N m, N, N m s/rad.
-->
<robot name="scara_test">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.1 -0.05 0.02" rpy="0 0 0.3"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.15" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.45" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="60" velocity="3.0"/>
    <dynamics damping="0.8" friction="0.4"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.16 0.005 -0.02" rpy="0.05 0.08 0.3"/>
      <mass value="4.2"/>
      <inertia ixx="0.0299869" ixy="-0.0271971" ixz="0.00683813" iyy="0.109579" iyz="0.00242778" izz="0.111434"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.325 0.01 -0.03" rpy="3.141592653589793 0 0.4"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="4.0"/>
    <dynamics damping="0.5" friction="0.25"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.13 -0.004 0.03" rpy="-0.1 0.04 0.2"/>
      <mass value="3.1"/>
      <inertia ixx="0.0140082" ixy="-0.00953157" ixz="0.00186173" iyy="0.0590355" iyz="7.3569e-05" izz="0.0579563"/>
    </inertial>
  </link>

  <joint name="camera_mount" type="fixed">
    <parent link="link2"/>
    <child link="camera"/>
    <origin xyz="0.08 0.04 -0.05" rpy="0.3 -0.2 1.1"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0.3 0.1"/>
      <mass value="0.35"/>
      <inertia ixx="0.000190855" ixy="4.09922e-06" ixz="-2.80911e-05" iyy="0.000150411" iyz="-2.81851e-06" izz="0.000108733"/>
    </inertial>
  </link>

  <joint name="quill" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.275 0.0 0.02" rpy="0 0 -0.25"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="0.2" effort="200" velocity="0.5"/>
    <dynamics damping="20.0" friction="5.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.002 -0.001 0.09" rpy="0.02 -0.03 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00419676" ixy="-2.1591e-06" ixz="0.000107892" iyy="0.00419856" iyz="7.19484e-05" izz="0.000604678"/>
    </inertial>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0.003 0.18" rpy="0.05 -0.03 0.7"/>
    <axis xyz="0 0.28 0.96"/>
    <limit lower="-3.0" upper="3.0" effort="8" velocity="6.0"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.01 0.004 0.03" rpy="0.3 0.1 -0.2"/>
      <mass value="0.6"/>
      <inertia ixx="0.0015848" ixy="-5.35398e-05" ixz="-4.2424e-05" iyy="0.00127363" iyz="0.000123249" izz="0.000941561"/>
    </inertial>
  </link>

  <joint name="tool_flange" type="fixed">
    <parent link="link4"/>
    <child link="tool0"/>
    <origin xyz="0.02 0.0 0.08" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tool0">
    <inertial>
      <origin xyz="0.0 0.005 0.03" rpy="0.1 0.2 0.3"/>
      <mass value="0.3"/>
      <inertia ixx="0.000398032" ixy="-2.46969e-05" ixz="-4.52774e-05" iyy="0.000491202" iyz="1.65659e-05" izz="0.000210766"/>
    </inertial>
  </link>

  <joint name="finger" type="prismatic">
    <parent link="tool0"/>
    <child link="finger_link"/>
    <origin xyz="0.0 0.01 0.05" rpy="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.03" effort="20" velocity="0.1"/>
  </joint>
  <link name="finger_link">
    <inertial>
      <origin xyz="0 0.004 0.01" rpy="0.2 0 0.1"/>
      <mass value="0.04"/>
      <inertia ixx="2.00938e-06" ixy="-9.34536e-08" ixz="-2.91577e-08" iyy="2.93142e-06" iyz="2.90605e-07" izz="1.5592e-06"/>
    </inertial>
  </link>
</robot>
