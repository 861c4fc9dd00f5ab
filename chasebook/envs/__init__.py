"""Layer 4, the chase in the hands of RL libraries: the options the views share, the Gymnasium
space ``Disc``, the PettingZoo parallel view, the single-agent Gymnasium view, the partner
policies, rendering and recordings, Stable-Baselines3 vector environments.

Independent of :mod:`chasebook.learner` (neither imports the other).  The views need optional
extras (``[gymnasium]``, ``[pettingzoo]``, ``[drl]``), so this ``__init__`` imports none of them.
"""
