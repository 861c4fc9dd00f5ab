"""chasebook: Tamakoshi & Ishii (2002) reproduced -- multiagent Q-learning with a normalized
Gaussian network on a continuous chase problem.

The public API:

* :class:`ChaseConfig` -- every parameter of the task, the learner, the network and the search;
* :class:`NGnet` -- the normalized Gaussian network of eqs. 2-8;
* :func:`mesh_search`, :func:`ngnet_mesh_search`, :func:`brute_force_argmax` -- §3.3's search;
* :class:`ChaseEnv` -- the chase problem of §3.1-3.2 (PettingZoo parallel conventions);
* :class:`QAgent` -- one chaser's Q-learning (eq. 1 with annealing);
* :func:`train`, :func:`train_batch` -- one trial, or many at once (identical results);
* :func:`evaluate`, :func:`evaluate_policy`, :func:`random_policy`, :func:`heuristic_policy`;
* :func:`save_agents`, :func:`load_agents`, :func:`save_result`, :func:`load_result`.
"""

from importlib.util import find_spec as _find_spec

from chasebook._version import __version__
from chasebook.argmax import brute_force_argmax, mesh_search, ngnet_mesh_search
from chasebook.baselines import heuristic_policy, random_policy
from chasebook.chase import AGENTS, ChaseEnv
from chasebook.config import ChaseConfig
from chasebook.engine import train_batch, train_many
from chasebook.evaluation import EvalResult, evaluate, evaluate_policy
from chasebook.io import load_agents, load_result, save_agents, save_result
from chasebook.mesh import Mesh
from chasebook.ngnet import NGnet
from chasebook.qlearning import QAgent
from chasebook.training import TrainResult, train

if _find_spec("gymnasium") is not None:
    # Gymnasium 1.x loads no plugin entry points: registering here is what makes
    # gymnasium.make("chasebook/Chase-v0") work after `import chasebook` (the pyproject entry
    # point serves Gymnasium releases that do load plugins)
    from chasebook.env_options import register_envs as _register_envs

    _register_envs()

__all__ = [
    "AGENTS", "ChaseConfig", "ChaseEnv", "EvalResult", "Mesh", "NGnet", "QAgent", "TrainResult",
    "brute_force_argmax", "evaluate", "evaluate_policy", "heuristic_policy", "load_agents",
    "load_result", "mesh_search", "ngnet_mesh_search", "random_policy", "save_agents",
    "save_result", "train", "train_batch", "train_many", "__version__",
]
