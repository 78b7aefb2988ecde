# One spatial referring expression (SRE) parsed into a predicate {relation: (figure, grounds...)}.
# "the red car to the right of the bakery" -> relation "right of", figure "red car", grounds ["bakery"].

# Lifted symbol that replaces this expression in the lifted command (a, b, c, d, h).
string symbol
# The whole referring expression as it appears in the command.
string expression
# Spatial relation, one of the known relations ("right of", "near", "between", ...);
# empty when the expression names a landmark directly with no relation.
string relation
# Phrase describing the landmark to find ("red car").
string figure
# Phrases of the reference landmarks: none (no relation), one, or two (for "between").
string[] grounds
