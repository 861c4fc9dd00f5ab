"""Layer 2, the function approximator: the normalized Gaussian network (§2.3, eqs. 2-8) and the
mesh of candidate actions its greedy search walks (§3.3).
"""
