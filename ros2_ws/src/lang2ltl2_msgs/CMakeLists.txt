cmake_minimum_required(VERSION 3.8)
project(lang2ltl2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(diagnostic_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SpatialPredicate.msg"
  "msg/LandmarkCandidate.msg"
  "msg/CandidateList.msg"
  "msg/SymbolGrounding.msg"
  "msg/GroundedLTL.msg"
  "msg/Waypoint.msg"
  "msg/Edge.msg"
  "msg/Landmark.msg"
  "msg/SemanticMap.msg"
  "msg/WaypointLabels.msg"
  "msg/Plan.msg"
  "msg/TaskStatus.msg"
  "srv/GroundCommand.srv"
  "srv/RecognizeSpatialReferences.srv"
  "srv/TranslateLifted.srv"
  "srv/GroundReferringExpressions.srv"
  "srv/GroundSpatialPredicate.srv"
  "srv/PlanTask.srv"
  "srv/GetMap.srv"
  "srv/SetEdgeBlocked.srv"
  "action/NavigateTo.action"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs diagnostic_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
