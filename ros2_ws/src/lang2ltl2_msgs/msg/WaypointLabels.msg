# The propositions (landmark ids) true at one waypoint of a plan.

string waypoint_id
string[] propositions
