<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lang2ltl2_zenoh</name>
  <version>0.1.0</version>
  <description>The Lang2LTL-2 graph across machines over zenoh: the zenoh_bridge node (allow-listed topics and the ground_command queryable, CDR payloads) and a ROS-free ground_command client.</description>
  <maintainer email="dev@lang2ltl2.invalid">Lang2LTL-2 developers</maintainer>
  <license>MIT</license>
  <!-- PyPI: eclipse-zenoh (zenoh's Python API; rmw_zenoh ships no wheel), rosbags (CDR
       without ROS, for the client). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>lang2ltl2_msgs</exec_depend>
  <exec_depend>lang2ltl2_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
