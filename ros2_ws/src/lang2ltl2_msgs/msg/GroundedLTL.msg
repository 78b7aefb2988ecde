# The grounding of one natural-language command (result of /ground_command and /grounded_ltl).

std_msgs/Header header
# The command as received.
string command
# Sequence number of the /nl_command command this answers, assigned by the grounding node in
# arrival order from 1; 0 for a /ground_command service call (services are not sequenced).
uint64 sequence
# True when a newer /nl_command arrived before this one was answered: the result is published
# for the record with success false, and the planner and the base never execute it.
bool superseded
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
# How far the system stands behind the result, in [0, 1]: the lowest of its parts' confidences
# (the translator's, each grounding's score); 0 when the command was refused before scoring.
float64 confidence
# The part that set confidence ("translation", "grounding of 'the cafe'", ...); on a refusal,
# the part that failed.
string weakest_part
