# The ranked landmark candidates for one phrase, best first.

# The phrase that was grounded.
string expression
# Top-k candidates, best first.
LandmarkCandidate[] candidates
