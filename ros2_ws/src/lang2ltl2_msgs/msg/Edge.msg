# An undirected, traversable edge between two waypoints.

string from_id
string to_id
# Traversal cost in metres (edge length).
float64 length
