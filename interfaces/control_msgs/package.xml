<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- Built by tools/build-interfaces.sh into the project's venvs only (no ROS distribution there);
     a Jazzy machine has the distribution's control_msgs and never builds this. -->
<package format="3">
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>
    The subset of control_msgs (Jazzy) that FollowJointTrajectory needs, for environments
    without a ROS distribution.
  </description>
  <maintainer email="slip-monitor@example.com">slip_monitor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
