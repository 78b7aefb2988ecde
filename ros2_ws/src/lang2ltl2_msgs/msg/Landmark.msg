# A landmark of the semantic map.

# Proposition id (DESIGN.md rule: "Panera Bread" -> "panera_bread").
string id
# Human-readable name ("Panera Bread"); may be empty for image-only objects.
string name
# OpenStreetMap-style tags (amenity, cuisine, addr:street, ...).
diagnostic_msgs/KeyValue[] tags
# Position in the map frame (metres).
geometry_msgs/Point position
# The waypoint where the landmark is (its proposition is true there).
string waypoint_id
# Captions describing the landmark's images.
string[] captions
# Where each caption came from (same length as captions), e.g. "rendered", "ocr", "remote:gpt-4o".
string[] caption_sources
# Images of the landmark.
sensor_msgs/CompressedImage[] images
