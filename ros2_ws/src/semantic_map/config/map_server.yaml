# Defaults of the map_server node (semantic_map). map_path: a map folder holding map.json;
# "" or "boston" serves the bundled demo map. frame_id: "" keeps the map's own frame ("map").
map_server:
  ros__parameters:
    map_path: ""
    frame_id: ""
