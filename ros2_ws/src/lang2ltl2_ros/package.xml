<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lang2ltl2_ros</name>
  <version>0.1.0</version>
  <description>What every Lang2LTL-2 node package shares on the ROS side: declaring parameters from a frozen config dataclass, and the named QoS profiles of the public contract.</description>
  <maintainer email="dev@lang2ltl2.invalid">Lang2LTL-2 developers</maintainer>
  <license>MIT</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <test_depend>lang2ltl2_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
