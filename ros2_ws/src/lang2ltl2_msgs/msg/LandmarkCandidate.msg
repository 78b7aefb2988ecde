# One landmark scored against a referring expression.

# Landmark id in the semantic map (lower-case proposition, e.g. "panera_bread").
string landmark_id
# Score in [0, 1]: cosine similarity (REG) or the product of figure and ground scores (SPG).
float64 score
