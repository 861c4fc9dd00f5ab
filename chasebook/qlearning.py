"""Q-learning with an NGnet Q-function (§2.2 and §2.4 of Tamakoshi & Ishii (2002)).

Each chaser owns a Q-function Q(s, a) on the 6-D input x = (s^p, s^c, a): the relative
positions of the prey and of the other chaser (scaled by ``config.input_scale``) and the action.
After a transition s -> s' with reward r, the target of eq. 1 is

.. math::

    T = r + \\beta \\max_{a'} Q(s', a')  \\qquad (T = r \\text{ at a terminal step}),

and the NGnet is trained by one gradient step of eq. 5 toward the convex blend
``d = (1 - eta_t) Q(s, a) + eta_t T`` of eq. 1 (eta_t in both places, open choice 1).  The
learning coefficient is annealed per episode, eta_t = gamma * eta_{t-1} (§2.4).

The array functions here work on stacks of P networks so that the batched training engine and
the one-agent :class:`QAgent` run exactly the same floating-point operations.  With the numba
backend (:func:`step_backend`) the update half of :func:`q_learning_step` runs as one compiled
call (:func:`chasebook._numba_step.q_update`), for QAgent and the engine alike.
"""

from __future__ import annotations

import numpy as np

from chasebook.argmax import Mesh, ngnet_mesh_search, search_backend
from chasebook.config import ChaseConfig
from chasebook.ngnet import NGnet, predict, sgd_step

__all__ = [
    "QAgent",
    "td_target",
    "blended_target",
    "init_q_networks",
    "greedy_actions",
    "q_learning_step",
    "step_backend",
]

OBS_DIM = 4
"""(s^p, s^c): two 2-D relative positions"""
ACTION_DIM = 2
INPUT_DIM = OBS_DIM + ACTION_DIM


def td_target(reward, next_value, terminated, beta: float):
    """Target of eq. 1: ``r + beta * max_a' Q(s', a')``, or ``r`` alone where ``terminated``."""
    reward = np.asarray(reward, dtype=float)
    next_value = np.asarray(next_value, dtype=float)
    return np.where(terminated, reward, reward + beta * next_value)


def blended_target(q_value, target, eta):
    """Right-hand side of eq. 1 with eta_t in both places: ``(1 - eta) Q + eta T``, written
    ``Q + eta (T - Q)``."""
    q_value = np.asarray(q_value, dtype=float)
    return q_value + eta * (np.asarray(target, dtype=float) - q_value)


def init_q_networks(config: ChaseConfig, rng: np.random.Generator, count: int):
    """Initial parameters of ``count`` Q-networks (open choice 2), drawn in order from ``rng``.

    For each network: state coordinates of the centres uniform in [-1, 1]^4, action coordinates
    uniform in the unit disc (radius sqrt(u), angle 2 pi v), all widths ``init_sigma`` and all
    weights ``init_weight``.

    Returns
    -------
    centres, alphas, weights : arrays (count, M, 6), (count, M), (count, M, 1)
    """
    m = config.n_units
    centres = np.empty((count, m, INPUT_DIM))
    for k in range(count):
        state = rng.uniform(-1.0, 1.0, size=(m, OBS_DIM))
        u = rng.random((m, 2))
        radius = np.sqrt(u[:, 0])
        angle = 2.0 * np.pi * u[:, 1]
        centres[k, :, :OBS_DIM] = state
        centres[k, :, OBS_DIM] = radius * np.cos(angle)
        centres[k, :, OBS_DIM + 1] = radius * np.sin(angle)
    alphas = np.full((count, m), config.init_sigma ** -2.0)
    weights = np.full((count, m, 1), float(config.init_weight))
    return centres, alphas, weights


def step_backend() -> str:
    """The backend of the Q-learning update (:func:`q_learning_step`) and of the batched
    engine's world step: ``"numba"`` (compiled kernels, :mod:`chasebook._numba_step`) or
    ``"numpy"`` (the reference functions ``ngnet.sgd_step`` and ``chase.step_positions``).

    It follows the search backend (:func:`chasebook.argmax.search_backend`):
    ``CHASEBOOK_SEARCH_BACKEND=numpy`` runs everything in NumPy.  The environment variable
    ``CHASEBOOK_STEP_BACKEND`` (``numba`` or ``numpy``) selects it on its own, e.g. the NumPy
    update with the compiled search; ``numba`` needs the numba search backend.

    The compiled world step is bitwise the reference's; the compiled update agrees with the
    reference to about 1e-15 relative (tested), not bitwise on every CPU, so the same seed
    gives the same run only with the same backend -- as for the search.
    """
    import os

    wanted = os.environ.get("CHASEBOOK_STEP_BACKEND", "")
    if wanted not in ("", "numba", "numpy"):
        raise ValueError(f"CHASEBOOK_STEP_BACKEND must be 'numba' or 'numpy', got {wanted!r}")
    search = search_backend()
    if wanted == "numba" and search != "numba":
        raise ValueError("CHASEBOOK_STEP_BACKEND=numba needs the numba search backend "
                         "(numba installed and CHASEBOOK_SEARCH_BACKEND not 'numpy')")
    return "numpy" if wanted == "numpy" or search == "numpy" else "numba"


def _compiled_update(backend, x, centres, alphas, weights, *per_network) -> bool:
    """Whether :func:`q_learning_step` runs its update compiled: the numba backend and a stack
    of Q-networks as the kernel takes it (anything else goes to the reference, which also
    raises the errors of bad input)."""
    backend = step_backend() if backend is None else backend
    if backend == "numpy":
        return False
    if backend != "numba":
        raise ValueError(f"backend must be 'numpy', 'numba' or None, got {backend!r}")
    shapes_ok = (isinstance(centres, np.ndarray) and isinstance(alphas, np.ndarray)
                 and isinstance(weights, np.ndarray) and centres.ndim == 3
                 and x.shape == (centres.shape[0], centres.shape[2])
                 and alphas.shape == centres.shape[:2]
                 and weights.shape == centres.shape[:2] + (1,))
    p = centres.shape[0] if shapes_ok else -1
    shapes_ok = shapes_ok and all(np.shape(v) in ((), (p,)) for v in per_network)
    return shapes_ok and all(a.dtype == np.float64 for a in (x, centres, alphas, weights))


def greedy_actions(obs: np.ndarray, centres, alphas, weights, mesh: Mesh, scale: float):
    """§3.3 search for P networks at P observations (P, 4) -> actions (P, 2), values (P,)."""
    return ngnet_mesh_search(obs * scale, centres, alphas, weights[..., 0], mesh)


def q_learning_step(obs, actions, rewards, next_obs, terminated, eta, centres, alphas, weights,
                    config: ChaseConfig, mesh: Mesh, *, backend: str | None = None):
    """One Q-learning update (eq. 1 through eqs. 5-8) for each of P networks, in place.

    Parameters
    ----------
    obs, next_obs : arrays (P, 4)
        Observations s and s'.
    actions : array (P, 2)
        Actions a taken in s (the greedy ones; the noise belongs to the world).
    rewards : array (P,)
    terminated : bool array (P,)
        True where s' is terminal (a capture); truncation is not termination.
    eta : float or array (P,)
        Learning coefficient eta_t of eq. 1.
    backend : {None, "numpy", "numba"}
        Of the update (see :func:`step_backend`, the default); the search has its own.

    Returns
    -------
    dict with ``q`` (Q(s, a) before the update), ``target`` (T), ``next_value``
    (max_a' Q(s', a')) and ``floored`` (alpha floor hits), each (P,).
    """
    scale = config.input_scale
    _, next_value = greedy_actions(next_obs, centres, alphas, weights, mesh, scale)
    x = np.concatenate([obs * scale, actions], axis=-1)                  # (P, 6)
    if _compiled_update(backend, x, centres, alphas, weights, rewards, terminated, eta):
        # the four steps below in one compiled call (chasebook._numba_step.q_update)
        from chasebook._numba_step import q_update

        q, target, floored = q_update(x, rewards, next_value, terminated, eta, centres, alphas,
                                      weights, config)
        return {"q": q, "target": target, "next_value": next_value, "floored": floored}
    q = predict(x[:, None, :], centres, alphas, weights)[:, 0, 0]
    target = td_target(rewards, next_value, terminated, config.beta)
    d = blended_target(q, target, eta)
    _, floored = sgd_step(x, d[:, None], centres, alphas, weights, config.rho,
                          alpha_floor=config.alpha_floor, learn_centres=config.learn_centres,
                          learn_alphas=config.learn_alphas)
    return {"q": q, "target": target, "next_value": next_value, "floored": floored}


class QAgent:
    """One chaser: an NGnet Q(s, a) over (s^p, s^c, a), its greedy policy and its update.

    Parameters
    ----------
    config : ChaseConfig
    net : NGnet, optional
        The Q-network (6 inputs, 1 output); by default a fresh one drawn from ``rng``.
    rng : numpy.random.Generator, optional
        Needed when ``net`` is not given.

    References
    ----------
    §2.2, §2.4 and §3.3 of Tamakoshi & Ishii (2002).
    """

    def __init__(self, config: ChaseConfig, net: NGnet | None = None,
                 rng: np.random.Generator | None = None):
        self.config = config
        self.mesh = Mesh.from_config(config)
        if net is None:
            if rng is None:
                raise ValueError("QAgent needs either a net or an rng to draw one")
            c, a, w = init_q_networks(config, rng, 1)
            net = NGnet(c[0], a[0], w[0])
        if net.input_dim != INPUT_DIM or net.output_dim != 1:
            raise ValueError(f"a Q-network maps {INPUT_DIM} inputs to 1 output, got {net!r}")
        self.net = net

    # stacked views of the single network (shape (1, ...)), shared with the kernels
    def _stack(self):
        return self.net.centres[None], self.net.alphas[None], self.net.weights[None]

    def _obs(self, obs, name="obs") -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        if obs.shape != (OBS_DIM,):
            raise ValueError(f"{name} must have shape ({OBS_DIM},), got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"{name} contains NaN or infinity")
        return obs

    def q_values(self, obs, actions) -> np.ndarray:
        """Q(s, a) for one observation and many actions (K, 2) -> (K,)."""
        obs = self._obs(obs)
        actions = np.asarray(actions, dtype=float)
        if actions.ndim != 2 or actions.shape[1] != ACTION_DIM:
            raise ValueError(f"actions must have shape (K, 2), got {actions.shape}")
        x = np.concatenate([np.broadcast_to(obs * self.config.input_scale,
                                            (actions.shape[0], OBS_DIM)), actions], axis=-1)
        return self.net.predict(x)[:, 0]

    def greedy(self, obs) -> tuple[np.ndarray, float]:
        """argmax_a Q(s, a) by the §3.3 mesh search: (action (2,), Q value)."""
        obs = self._obs(obs)
        c, a, w = self._stack()
        actions, values = greedy_actions(obs[None], c, a, w, self.mesh, self.config.input_scale)
        return actions[0], float(values[0])

    def update(self, obs, action, reward: float, next_obs, terminated: bool, eta: float) -> dict:
        """One Q-learning update toward eq. 1's target (see :func:`q_learning_step`)."""
        obs = self._obs(obs)
        next_obs = self._obs(next_obs, "next_obs")
        action = np.asarray(action, dtype=float)
        if action.shape != (ACTION_DIM,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action must be a finite array of shape (2,), got {action!r}")
        if not np.isfinite(reward):
            raise ValueError(f"reward must be finite, got {reward!r}")
        if not 0 <= eta <= 1:       # 0: an annealed eta_t that underflowed (no more learning)
            raise ValueError(f"eta must lie in [0, 1], got {eta!r}")
        c, a, w = self._stack()
        out = q_learning_step(obs[None], action[None], np.array([reward], dtype=float),
                              next_obs[None], np.array([bool(terminated)]), eta, c, a, w,
                              self.config, self.mesh)
        return {k: v[0] for k, v in out.items()}

    def copy(self) -> "QAgent":
        return QAgent(self.config, self.net.copy())
