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
