<?xml version="1.0"?>
<!-- ABB IRB 140 with the Schunk PG 70 parallel gripper: the thesis's standard DH
     table (Table 3.2) written as URDF. Joint k+1's origin in link k is the fixed
     part of A_k = Rot_z(theta_k) Trans_z(d_k) Trans_x(a_k) Rot_x(alpha_k), i.e.
     xyz = (a cos theta_off, a sin theta_off, d), rpy = (alpha, 0, theta_off).
     Joint 6 reads -26 deg at its true zero, hence theta_off,6 = +26 deg;
     d6 = 65 mm flange + 169.9 mm sensor and gripper = 234.9 mm (3.8.2).
     The fingers slide +-z6 by half the finger gap each; finger_joint_2 mimics
     finger_joint_1, so the gap q7 = finger_joint_1 + finger_joint_2.
     Kinematics only: no inertias or meshes. -->
<robot name="irb140_pg70">
  <link name="base_link"/>
  <link name="link_1"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="link_2"/>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.07 0.0 0.352" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="link_3"/>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.0 -0.36 0.0" rpy="0.0 0.0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="link_4"/>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="link_5"/>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.0 0.38" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="link_6"/>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="0" velocity="10"/>
  </joint>
  <link name="finger_1"/>
  <joint name="finger_joint_1" type="prismatic">
    <parent link="link_6"/>
    <child link="finger_1"/>
    <origin xyz="0.0 0.0 0.2349" rpy="-1.5707963267948966 0.0 0.4537856055185257"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.035" effort="0" velocity="0.1"/>
  </joint>
  <link name="finger_2"/>
  <joint name="finger_joint_2" type="prismatic">
    <parent link="link_6"/>
    <child link="finger_2"/>
    <origin xyz="0.0 0.0 0.2349" rpy="-1.5707963267948966 0.0 0.4537856055185257"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.035" effort="0" velocity="0.1"/>
    <mimic joint="finger_joint_1" multiplier="1.0" offset="0.0"/>
  </joint>
</robot>
