"""Layer 2, the chase task of §3.1-3.2, independent of any learner: the torus geometry, the moves,
the prey's rule, the rewards, the environment that plays them; the situations of Fig. 6; the
discrete pursuit grid; the random and heuristic chasers.
"""
