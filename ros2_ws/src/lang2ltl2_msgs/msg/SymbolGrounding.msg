# How one lifted symbol was grounded to a landmark of the map.

# Lifted symbol (a, b, c, d, h).
string symbol
# The referring expression the symbol stands for.
string expression
# Chosen landmark id: the proposition that replaces the symbol in the grounded LTL.
string landmark_id
# Score of the chosen landmark (see LandmarkCandidate.score).
float64 score
# Top-k candidates considered for the figure, best first.
LandmarkCandidate[] candidates
# Close alternatives: the other candidates whose score is within the grounding node's
# ambiguity margin of the chosen one, best first; empty when the choice is clear. The chosen
# landmark is still grounded; an interface can ask "which cafe?" with these.
LandmarkCandidate[] alternatives
