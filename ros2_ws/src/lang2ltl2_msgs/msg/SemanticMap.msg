# A whole semantic map: waypoint graph plus landmarks. Published latched on /semantic_map.

std_msgs/Header header
# Map name (folder name of the map on disk).
string name
Waypoint[] waypoints
Edge[] edges
Landmark[] landmarks
