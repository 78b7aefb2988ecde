# Progress of the simulated base executing a plan (published on /task_status).

uint8 IDLE=0
uint8 RUNNING=1
uint8 DONE=2
uint8 ABORTED=3

std_msgs/Header header
uint8 state
# The formula being executed.
string ltl
# The command being executed and its /nl_command sequence number (0: not from /nl_command).
string command
uint64 sequence
# Waypoint the base is at (or last reached).
string current_waypoint
# Waypoints reached so far in this plan, in order.
string[] visited
# Automaton state after the last waypoint reached (-1 when no automaton is tracked).
int32 automaton_state
# "satisfied", "owed" (still needs more) or "violated".
string progress
# Human-readable detail (why aborted, what is still owed).
string message
