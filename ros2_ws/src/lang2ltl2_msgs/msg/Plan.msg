# The planner's answer to one grounded LTL formula (published on /plan).

std_msgs/Header header
# The command and grounded formula this plan answers.
string command
string ltl
# Sequence number of the /nl_command command this plan answers (GroundedLTL.sequence; 0 when the
# plan came from a /plan_task call).
uint64 sequence
# False when the task is refused; reason then says why (and which part of the formula).
bool feasible
string reason
# Finite part of the run, start waypoint first.
string[] waypoints
# Repeated part of a lasso (empty for finite plans): the base walks it until stopped.
string[] cycle
# True when cycle is non-empty (a task that needs infinite behaviour).
bool is_lasso
# For each waypoint of waypoints and then of cycle, the propositions true there.
WaypointLabels[] labels
# Total edge length of waypoints plus one pass of cycle (metres).
float64 cost
