"""The chase's own Gymnasium space: :class:`Disc`, the action set of §3.1 (optional extra
``chasebook[gymnasium]``; it needs Gymnasium only, not PettingZoo).

Both environment views offer it with ``action_space="disc"``: the single-agent Gymnasium view
(:mod:`chasebook.envs.gym_env`) and the PettingZoo view (:mod:`chasebook.envs.pettingzoo_env`,
which re-exports it).  :class:`Disc` is registered with Gymnasium's ``flatten``/``unflatten``/
``flatdim``/``flatten_space`` (it flattens to ``Box(-r, r, (2,))``) and with the vector
utilities ``batch_space``/``iterate``/``concatenate``/``create_empty_array``, so Gymnasium's and
SuperSuit's vector environments accept it too.

References
----------
Tamakoshi, H. & Ishii, S. (2002). Multiagent reinforcement learning applied to a chase problem in
a continuous world. *Artificial Life and Robotics* 5, 202-206.
"""

from __future__ import annotations

from collections.abc import Iterable
from copy import deepcopy
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.spaces import utils as space_utils
    from gymnasium.vector import utils as vector_utils
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("chasebook.envs.spaces needs Gymnasium: "
                      "pip install chasebook[gymnasium]") from exc

from chasebook.base.checks import check_real
from chasebook.envs.options import action_in_disc, space_dtype
from chasebook.task.actions import ACTION_TOLERANCE
from chasebook.task.chase import uniform_disc_from_uniforms, vector_norm

__all__ = ["Disc"]


# --------------------------------------------------------------------------------- Disc
class Disc(gymnasium.spaces.Space[np.ndarray]):
    """The action set of §3.1 of Tamakoshi & Ishii (2002): 2-D vectors with ``|a| <= radius``.

    ``sample()`` draws uniformly in the disc from the space's own ``np_random`` (seeded with
    :meth:`seed`), so every sample is a valid action; a ``Box`` would sample its corners too.
    Gymnasium's flattening utilities treat it as ``Box(-radius, radius, (2,), dtype)``.

    Parameters
    ----------
    radius : float
        Radius of the disc (``max_move``), finite and positive.
    seed : int or numpy.random.Generator, optional
        Seed of the space's generator.
    dtype : numpy.float64 or numpy.float32
        Of the samples.  A float32 sample is the float64 one rounded, moved toward the centre by
        an ulp or two where rounding put it outside the disc; the float64 samples are the same
        draws as ever.
    """

    def __init__(self, radius: float = 1.0, seed: int | np.random.Generator | None = None,
                 dtype: Any = np.float64):
        self.radius = check_real("Disc radius", radius, 0.0, low_open=True)
        super().__init__(shape=(2,), dtype=space_dtype(dtype), seed=seed)

    @property
    def is_np_flattenable(self) -> bool:
        """Flattens to ``Box(-radius, radius, (2,), dtype)`` (registered below)."""
        return True

    def sample(self, mask: Any = None, probability: Any = None) -> np.ndarray:
        """A point uniform in the disc, ``(2,)`` of the space's dtype; masks are not
        supported."""
        if mask is not None or probability is not None:
            raise ValueError("Disc.sample() does not support masks or probabilities")
        u = self.np_random.random(2)
        a = uniform_disc_from_uniforms(u[0], u[1], self.radius)
        if self.dtype == np.float64:
            return a
        a = a.astype(self.dtype)
        while float(vector_norm(a.astype(np.float64))) > self.radius + ACTION_TOLERANCE:
            a = np.nextafter(a, np.zeros_like(a))        # rounded outside: one ulp inward
        return a

    def contains(self, x: Any) -> bool:
        """Whether ``x`` is an action of the disc: an array or sequence of shape ``(2,)`` of
        real numbers (integers or floats), finite, with ``|x| <= radius`` (up to
        :data:`chasebook.task.actions.ACTION_TOLERANCE`).  Bools, strings, complex numbers and
        other objects are not actions, even when NumPy could convert them.  This is exactly what
        :meth:`ChaseParallelEnv.step` accepts with ``out_of_disc="error"`` (the same check)."""
        try:
            action_in_disc(x, "x", self.radius, "error")
        except (TypeError, ValueError):
            return False
        return True

    def __repr__(self) -> str:
        if self.dtype == np.float64:
            return f"Disc(radius={self.radius})"
        return f"Disc(radius={self.radius}, dtype={self.dtype.name})"

    def __eq__(self, other: Any) -> bool:
        return (isinstance(other, Disc) and other.radius == self.radius
                and other.dtype == self.dtype)

    def __hash__(self) -> int:
        return hash(("Disc", self.radius, self.dtype.name))

    def to_jsonable(self, sample_n: Any) -> list[list[float]]:
        return [np.asarray(sample, dtype=np.float64).tolist() for sample in sample_n]

    def from_jsonable(self, sample_n: list[Any]) -> list[np.ndarray]:
        return [np.asarray(sample, dtype=self.dtype) for sample in sample_n]

    @property
    def low(self) -> np.ndarray:
        """Lower corner ``(-radius, -radius)`` of the bounding square (what wrappers that clip
        to ``low``/``high``, such as SuperSuit's ``clip_actions_v0``, read)."""
        return np.full(2, -self.radius, dtype=self.dtype)

    @property
    def high(self) -> np.ndarray:
        """Upper corner ``(radius, radius)`` of the bounding square."""
        return np.full(2, self.radius, dtype=self.dtype)

    def as_box(self) -> spaces.Box:
        """The bounding ``Box(-radius, radius, (2,), dtype)`` (what it flattens to)."""
        return spaces.Box(-self.radius, self.radius, shape=(2,), dtype=self.dtype)


# Gymnasium's flattening utilities: a Disc is a 2-vector of its dtype, bounded by its radius
@space_utils.flatdim.register(Disc)
def _flatdim_disc(space: Disc) -> int:
    return 2


@space_utils.flatten.register(Disc)
def _flatten_disc(space: Disc, x: Any) -> np.ndarray:
    return np.asarray(x, dtype=space.dtype).flatten()


@space_utils.unflatten.register(Disc)
def _unflatten_disc(space: Disc, x: Any) -> np.ndarray:
    return np.asarray(x, dtype=space.dtype).reshape(2)


@space_utils.flatten_space.register(Disc)
def _flatten_space_disc(space: Disc) -> spaces.Box:
    return space.as_box()


@space_utils.is_space_dtype_shape_equiv.register(Disc)
def _equiv_disc(space_1: Disc, space_2: Any) -> bool:
    return (isinstance(space_2, Disc) and space_1.shape == space_2.shape
            and space_1.dtype == space_2.dtype)


# Gymnasium's vector utilities (used by SuperSuit's vector environments): a batch of n discs
# is stored as an (n, 2) array of the space's dtype
@vector_utils.batch_space.register(Disc)
def _batch_space_disc(space: Disc, n: int = 1) -> spaces.Box:
    return spaces.Box(-space.radius, space.radius, shape=(n, 2), dtype=space.dtype,
                      seed=deepcopy(space.np_random))


@vector_utils.iterate.register(Disc)
def _iterate_disc(space: Disc, items: Any) -> Iterable[Any]:
    try:
        return iter(items)
    except TypeError as exc:
        raise TypeError(f"Unable to iterate over the following elements: {items}") from exc


@vector_utils.concatenate.register(Disc)
def _concatenate_disc(space: Disc, items: Iterable[Any], out: np.ndarray) -> np.ndarray:
    return np.stack([np.asarray(item, dtype=space.dtype) for item in items], axis=0, out=out)


@vector_utils.create_empty_array.register(Disc)
def _create_empty_array_disc(space: Disc, n: int = 1, fn: Any = np.zeros) -> np.ndarray:
    return fn((n, 2), dtype=space.dtype)
