"""Layer 4, the chase in the hands of RL libraries; independent of :mod:`chasebook.learner`.

``options``
    what the views share: action space, out-of-disc rule, dtype, the Gymnasium id.
``spaces``
    ``Disc``, the Gymnasium space of §3.1's actions (extra ``[gymnasium]``).
``pettingzoo_env``
    :class:`ChaseParallelEnv`, the PettingZoo parallel view (extra ``[pettingzoo]``).
``gym_env``
    ``make_single_agent_env``: one chaser learns, the other follows a given policy (extra
    ``[gymnasium]``, no PettingZoo).
``policies``
    partner policies in the forms users bring (names, agents, models with ``predict``).
``render``
    RGB frames, a live window and GIF/MP4 recordings of episodes.
``shaping``
    potential-based reward shaping (``shaped_env``, ``vec_shaping``).
``sb3_support``
    Stable-Baselines3 vector environments of both views (extra ``[drl]``).

The views need optional extras, so this ``__init__`` imports none of them.
"""
