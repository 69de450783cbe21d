# One place on a sign, its arrows, and a probability per arrow (SignLoc layout).
string place
string[] directions
float64[] probs
