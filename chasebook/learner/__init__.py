"""Layer 4, one chaser's learning: the coarse-to-fine search for the greedy action (§3.3),
Q-learning with the annealed learning coefficient (eq. 1, §2.4), one step of many episodes
(``rollout``), and tabular Q-learning on the pursuit grid (chapter 2).
"""
