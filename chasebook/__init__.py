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

from chasebook.base.config import ChaseConfig
from chasebook.base.version import __version__
from chasebook.learner.argmax import brute_force_argmax, mesh_search, ngnet_mesh_search
from chasebook.learner.qlearning import QAgent
from chasebook.learning.engine import train_batch, train_many
from chasebook.learning.evaluation import EvalResult, evaluate, evaluate_policy
from chasebook.learning.io import load_agents, load_result, save_agents, save_result
from chasebook.learning.training import TrainResult, train
from chasebook.model.mesh import Mesh
from chasebook.model.ngnet import NGnet
from chasebook.task.baselines import heuristic_policy, random_policy
from chasebook.task.chase import AGENTS
from chasebook.task.env import ChaseEnv

if _find_spec("gymnasium") is not None:
    # Gymnasium 1.x loads no plugin entry points: registering here is what makes
    # gymnasium.make("chasebook/Chase-v0") work after `import chasebook` (the pyproject entry
    # point serves Gymnasium releases that do load plugins)
    from chasebook.envs.options import register_envs as _register_envs

    _register_envs()

__all__ = [
    "AGENTS", "ChaseConfig", "ChaseEnv", "EvalResult", "Mesh", "NGnet", "QAgent", "TrainResult",
    "brute_force_argmax", "evaluate", "evaluate_policy", "heuristic_policy", "load_agents",
    "load_result", "mesh_search", "ngnet_mesh_search", "random_policy", "save_agents",
    "save_result", "train", "train_batch", "train_many", "__version__",
]
