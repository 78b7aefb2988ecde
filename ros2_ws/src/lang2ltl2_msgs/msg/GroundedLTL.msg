# The grounding of one natural-language command (result of /ground_command and /grounded_ltl).

std_msgs/Header header
# The command as received.
string command
# True when every step succeeded and ltl is usable by the planner.
bool success
# Empty on success; otherwise a sentence a person can act on (what was wrong, what to do).
string error
# The command with each spatial referring expression replaced by a symbol ("go to a, then b").
string lifted_command
# Lifted LTL formula in Spot infix syntax over the symbols ("F(a & F b) & G !c").
string lifted_ltl
# Grounded LTL formula: lifted_ltl with each symbol replaced by its landmark id.
string ltl
# The spatial predicates recognized in the command, one per symbol.
SpatialPredicate[] spatial_predicates
# The grounding of each symbol.
SymbolGrounding[] groundings
# Name of the semantic map the command was grounded in.
string map_name
