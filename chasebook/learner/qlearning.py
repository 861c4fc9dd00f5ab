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
backend (:func:`chasebook.base.backends.step_backend`) the update half of :func:`q_learning_step`
runs as one compiled call (:func:`chasebook.kernels.update.q_update`), for QAgent and the engine
alike.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from chasebook.base import detmath
from chasebook.base.backends import check_backend, step_backend
from chasebook.base.checks import check_int
from chasebook.base.config import ChaseConfig
from chasebook.learner.argmax import SearchResult, StackSearch, ngnet_mesh_search
from chasebook.model.mesh import Mesh
from chasebook.model.ngnet import NGnet, predict, sgd_step

__all__ = [
    "QAgent",
    "QUpdate",
    "DiscValues",
    "td_target",
    "blended_target",
    "init_q_networks",
    "greedy_actions",
    "q_learning_step",
    "OBS_DIM",
    "ACTION_DIM",
    "INPUT_DIM",
]

OBS_DIM = 4
"""(s^p, s^c): two 2-D relative positions"""
ACTION_DIM = 2
"""a: a move in the plane"""
INPUT_DIM = OBS_DIM + ACTION_DIM
"""x = (s^p, s^c, a)"""


class QUpdate(NamedTuple):
    """What one Q-learning update computed, per network (arrays (P,); scalars from QAgent)."""

    q: np.ndarray
    """Q(s, a) before the update"""
    target: np.ndarray
    """T of eq. 1"""
    next_value: np.ndarray
    """max_a' Q(s', a') by the §3.3 search"""
    floored: np.ndarray
    """how many alpha_i hit the floor"""


class DiscValues(NamedTuple):
    """Q(s, .) of one chaser on a square grid over its action disc."""

    grid: np.ndarray
    """coordinates of the grid on each axis, (n,)"""
    q: np.ndarray
    """Q on grid x grid, indexed [x, y], NaN outside the disc |a| <= max_move, (n, n)"""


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
        centres[k, :, :OBS_DIM] = state
        centres[k, :, OBS_DIM] = radius * detmath.cos_turns(u[:, 1])
        centres[k, :, OBS_DIM + 1] = radius * detmath.sin_turns(u[:, 1])
    alphas = np.full((count, m), 1.0 / (config.init_sigma * config.init_sigma))
    weights = np.full((count, m, 1), float(config.init_weight))
    return centres, alphas, weights


def _check_stack(x, centres, alphas, weights, per_network) -> None:
    """The stack of Q-networks :func:`q_learning_step` updates in place, checked."""
    for name, arr in (("centres", centres), ("alphas", alphas), ("weights", weights)):
        if not isinstance(arr, np.ndarray) or arr.dtype != np.float64:
            raise TypeError(f"{name} must be a float64 numpy array (updated in place), got "
                            f"{getattr(arr, 'dtype', type(arr).__name__)}")
    if centres.ndim != 3:
        raise ValueError(f"centres must have shape (P, M, N), got {centres.shape}")
    p, m, n_in = centres.shape
    if (x.shape != (p, n_in) or alphas.shape != (p, m) or weights.shape != (p, m, 1)):
        raise ValueError(f"for {p} networks of {m} units: obs + actions must be ({p}, {n_in}), "
                         f"alphas ({p}, {m}), weights ({p}, {m}, 1); got {x.shape}, "
                         f"{alphas.shape}, {weights.shape}")
    for name, value in per_network.items():
        if np.shape(value) not in ((), (p,)):
            raise ValueError(f"{name} must be a scalar or have shape ({p},), got "
                             f"{np.shape(value)}")


def greedy_actions(obs: np.ndarray, centres, alphas, weights, mesh: Mesh,
                   scale: float) -> StackSearch:
    """§3.3 search for P networks at P observations (P, 4): actions (P, 2), values (P,) and the
    search path."""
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
        Of the update (:func:`chasebook.base.backends.step_backend` by default); the search has its
        own.

    Returns
    -------
    QUpdate
        ``q`` (Q(s, a) before the update), ``target`` (T), ``next_value`` (max_a' Q(s', a'))
        and ``floored`` (alpha floor hits), each (P,).

    Raises
    ------
    TypeError, ValueError
        Parameters that are not float64 arrays, or shapes that do not match.
    """
    scale = config.input_scale
    next_value = greedy_actions(next_obs, centres, alphas, weights, mesh, scale).values
    x = np.concatenate([obs * scale, actions], axis=-1)                  # (P, 6)
    _check_stack(x, centres, alphas, weights,
                 {"rewards": rewards, "terminated": terminated, "eta": eta})
    if check_backend(backend, step_backend) == "numba":
        # the four steps below in one compiled call (chasebook.kernels.update.q_update)
        # import cost: the compiled kernels load only on the numba backend
        from chasebook.kernels.update import q_update

        q, target, floored = q_update(x, rewards, next_value, terminated, eta, centres, alphas,
                                      weights, config)
        return QUpdate(q, target, next_value, floored)
    q = predict(x[:, None, :], centres, alphas, weights)[:, 0, 0]
    target = td_target(rewards, next_value, terminated, config.beta)
    d = blended_target(q, target, eta)
    _, floored = sgd_step(x, d[:, None], centres, alphas, weights, config.rho,
                          alpha_floor=config.alpha_floor, learn_centres=config.learn_centres,
                          learn_alphas=config.learn_alphas)
    return QUpdate(q, target, next_value, floored)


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
            centres, alphas, weights = init_q_networks(config, rng, 1)
            net = NGnet(centres[0], alphas[0], weights[0])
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
        found = greedy_actions(obs[None], *self._stack(), self.mesh, self.config.input_scale)
        return found.actions[0], float(found.values[0])

    def search(self, obs, mesh: Mesh | None = None) -> SearchResult:
        """The §3.3 search of Q(s, .) with its path: the action of :meth:`greedy`, its value, the
        circle centres a_0, ..., a_n and the number of candidates evaluated.

        ``mesh`` defaults to the agent's (from its configuration); another mesh (say a much
        finer one, for a reference maximum) searches the same Q.
        """
        obs = self._obs(obs)
        mesh = self.mesh if mesh is None else mesh
        found = greedy_actions(obs[None], *self._stack(), mesh, self.config.input_scale)
        path = [centre[0] for centre in found.path]
        evaluations = sum(int(mesh.level_points(path[level], level).valid.sum())
                          for level in range(len(mesh.radii)))
        return SearchResult(action=found.actions[0], value=np.float64(found.values[0]),
                            path=path, evaluations=evaluations)

    def q_over_disc(self, obs, resolution: int = 61) -> DiscValues:
        """Q(s, a) on a ``resolution x resolution`` grid over the action disc (NaN outside it),
        the heat maps of Figs. 6-7."""
        check_int("resolution", resolution, 2)
        max_move = self.config.max_move
        grid = np.linspace(-max_move, max_move, resolution)
        xx, yy = np.meshgrid(grid, grid, indexing="ij")
        inside = xx * xx + yy * yy <= max_move * max_move
        q = np.full(xx.shape, np.nan)
        q[inside] = self.q_values(obs, np.stack([xx[inside], yy[inside]], axis=-1))
        return DiscValues(grid, q)

    def update(self, obs, action, reward: float, next_obs, terminated: bool,
               eta: float) -> QUpdate:
        """One Q-learning update toward eq. 1's target (see :func:`q_learning_step`); the
        fields of the returned :class:`QUpdate` are this network's scalars."""
        obs = self._obs(obs)
        next_obs = self._obs(next_obs, "next_obs")
        action = np.asarray(action, dtype=float)
        if action.shape != (ACTION_DIM,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action must be a finite array of shape (2,), got {action!r}")
        if not np.isfinite(reward):
            raise ValueError(f"reward must be finite, got {reward!r}")
        if not 0 <= eta <= 1:       # 0: an annealed eta_t that underflowed (no more learning)
            raise ValueError(f"eta must lie in [0, 1], got {eta!r}")
        out = q_learning_step(obs[None], action[None], np.array([reward], dtype=float),
                              next_obs[None], np.array([bool(terminated)]), eta, *self._stack(),
                              self.config, self.mesh)
        return QUpdate(*(v[0] for v in out))

    def copy(self) -> "QAgent":
        return QAgent(self.config, self.net.copy())
