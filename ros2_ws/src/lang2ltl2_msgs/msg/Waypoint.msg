# One waypoint of a GraphNav-style map.

# Waypoint id, unique in the map.
string id
# Pose in the map frame (metres).
geometry_msgs/Pose pose
# Free-form annotations (key, value), e.g. ("street", "Main St").
diagnostic_msgs/KeyValue[] annotations
# Snapshot images taken at this waypoint (JPEG or PNG; format field says which).
sensor_msgs/CompressedImage[] images
