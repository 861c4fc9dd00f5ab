"""Layer 4, one chaser's learning.

``argmax``
    the coarse-to-fine search for the greedy action of §3.3 (``mesh_search``,
    ``ngnet_mesh_search``, ``brute_force_argmax``).
``qlearning``
    :class:`QAgent`: eq. 1 with an NGnet Q and the annealed learning coefficient of §2.4
    (``td_target``, ``q_learning_step``, ``greedy_actions``).
``rollout``
    one step of many episodes: per-episode draws and the world step of the backend.
``tabular``
    tabular Q-learning on the pursuit grid (chapter 2: ``train_tabular``,
    ``continuous_table_size``).
"""
