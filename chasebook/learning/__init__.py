"""Layer 5, trials: ``training.train`` (one trial read top to bottom, the book's listing and the
tests' oracle), ``engine.train_batch`` (many trials at once, bit for bit ``train``), greedy
evaluation, and saving and loading agents and results.
"""
