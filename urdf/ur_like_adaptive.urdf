<?xml version="1.0"?>
<!-- SYNTHETIC robot for config/ur_bottle.yaml: a UR-like six-joint arm with
     UR5e-like standard DH lengths (d1 = 162.5 mm, a2 = -425 mm, a3 = -392.2 mm,
     d4 = 133.3 mm, d5 = 99.7 mm, d6 = 99.6 mm; alpha = 90, 0, 0, 90, -90, 0 deg),
     each DH row written as a joint origin, and an adaptive two-finger gripper
     (Robotiq 2F-85-like: 85 mm stroke, pads 150 mm out from the flange)
     reduced to two prismatic fingers, the second mimicking the first, so the
     finger gap is their sum. Written for slip_monitor, not a vendor file: no
     inertias, meshes or the fingers' linkage. -->
<robot name="ur_like_adaptive">
  <link name="base_link"/>
  <link name="shoulder_link"/>
  <link name="upper_arm_link"/>
  <link name="forearm_link"/>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="tool0"/>
  <link name="gripper_base"/>
  <link name="left_pad"/>
  <link name="right_pad"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.14"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.14"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.14"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="6.28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 -0.0997 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="6.28"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0.0996 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="6.28"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="gripper_mount" type="fixed">
    <parent link="tool0"/><child link="gripper_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Each pad's origin is its contact centre; finger joint 0 is closed, 42.5 mm each fully open. -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="left_pad"/>
    <origin xyz="0 0 0.150" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.0425" effort="235" velocity="0.15"/>
  </joint>
  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="right_pad"/>
    <origin xyz="0 0 0.150" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0425" effort="235" velocity="0.15"/>
    <mimic joint="left_finger_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
