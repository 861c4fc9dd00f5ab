"""The normalized Gaussian network (NGnet) of §2.3 of Tamakoshi & Ishii (2002).

The model (eqs. 2-3) is

.. math::

    y(x) = \\sum_i N_i(x) w_i, \\qquad N_i(x) = g_i(x) / \\sum_k g_k(x), \\qquad
    g_i(x) = (2\\pi)^{-N/2} \\sigma_i^{-N} \\exp(-|x - \\mu_i|^2 / 2\\sigma_i^2),

with the squared distance that eq. 3 misprints as ``|x - mu_i|``.  It is trained by gradient
descent on E = |d - y|^2 / 2 (eqs. 4-5) with the analytic gradients of eqs. 6-8, where
alpha_i = sigma_i^-2 is the parameter that eq. 7 differentiates.

The module has two layers:

* array *kernels* (:func:`log_gaussians`, :func:`activations`, :func:`predict`,
  :func:`gradients`, :func:`sgd_step`) that work on stacks of networks with any leading batch
  shape, so a batched training engine can update many networks at once with exactly the same
  floating-point operations as a single network;
* the :class:`NGnet` class, a thin owner of one network's parameters that calls the kernels.

All activations are computed in the log domain: in 6-D, every g_i can underflow to zero far
from the centres, and a naive ratio would give 0/0.

References
----------
Tamakoshi & Ishii (2002), eqs. 2-8.  Moody, J. & Darken, C. (1989). Fast learning in networks of
locally-tuned processing units. *Neural Computation* 1, 281-294.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from chasebook.base import detmath
from chasebook.base.checks import check_int

__all__ = [
    "LOG_2PI",
    "NGnet",
    "NGnetGradients",
    "NGnetStep",
    "log_gaussian_exponent",
    "log_gaussians",
    "activations",
    "predict",
    "gradients",
    "sgd_step",
]

LOG_2PI = detmath.LOG_2PI
"""log(2 pi), correctly rounded, in the normalisation of every Gaussian (the compiled kernels
use the same value)"""


# ------------------------------------------------------------------------------------- kernels
def log_gaussian_exponent(sq: np.ndarray, alphas: np.ndarray, n_in: int, *,
                          per_point: bool = False) -> np.ndarray:
    """``log g_i = (N/2) log(alpha_i / 2 pi) - alpha_i |x - mu_i|^2 / 2`` (eq. 3), in N = ``n_in``
    dimensions, from the squared distances ``sq`` (..., M) and the inverse variances ``alphas``
    (..., M); with ``per_point`` ``sq`` is (..., K, M), K inputs per network.  The one place the
    NumPy side writes this expression (the normalisation is taken once per unit)."""
    log_norm = 0.5 * n_in * (detmath.log(alphas) - LOG_2PI)
    if per_point:
        return log_norm[..., None, :] - 0.5 * alphas[..., None, :] * sq
    return log_norm - 0.5 * alphas * sq


def log_gaussians(x: np.ndarray, centres: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Log of every Gaussian g_i(x) of eq. 3 (with the squared distance).

    Parameters
    ----------
    x : array (..., K, N)
        K input points per network.
    centres : array (..., M, N)
        Centres mu_i.
    alphas : array (..., M)
        Inverse variances alpha_i = sigma_i^-2 (positive).

    Returns
    -------
    array (..., K, M)
        ``log g_i(x_k) = (N/2) log(alpha_i / 2 pi) - alpha_i |x_k - mu_i|^2 / 2``.
    """
    diff = x[..., :, None, :] - centres[..., None, :, :]
    sq = np.sum(diff * diff, axis=-1)
    return log_gaussian_exponent(sq, alphas, x.shape[-1], per_point=True)


def _softmax(log_g: np.ndarray) -> np.ndarray:
    shifted = log_g - np.max(log_g, axis=-1, keepdims=True)
    e = detmath.exp(shifted)
    return e / np.sum(e, axis=-1, keepdims=True)


def activations(x: np.ndarray, centres: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Normalized activations N_i(x) of eq. 2, computed stably (log-sum-exp).

    Returns an array (..., K, M) whose last axis sums to one for every input, however far the
    input lies from every centre.
    """
    return _softmax(log_gaussians(x, centres, alphas))


def predict(x: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
            weights: np.ndarray) -> np.ndarray:
    """NGnet output y(x) = sum_i N_i(x) w_i (eq. 2): (..., K, N) -> (..., K, D)."""
    act = activations(x, centres, alphas)
    return np.sum(act[..., :, :, None] * weights[..., None, :, :], axis=-2)


@dataclass
class NGnetGradients:
    """Gradients of E = |d - y|^2 / 2 for one sample (eqs. 6-8) and the quantities behind them."""

    centres: np.ndarray
    """dE/dmu_i, eq. 6, shape (..., M, N)"""
    alphas: np.ndarray
    """dE/dalpha_i, eq. 7, shape (..., M)"""
    weights: np.ndarray
    """dE/dw_ij, eq. 8, shape (..., M, D)"""
    output: np.ndarray
    """y(x) before the step, shape (..., D)"""
    activations: np.ndarray
    """N_i(x), shape (..., M)"""


def gradients(x: np.ndarray, d: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
              weights: np.ndarray) -> NGnetGradients:
    """Analytic gradients of eqs. 6-8 for one sample per network.

    Parameters
    ----------
    x : array (..., N)
        One input per network.
    d : array (..., D)
        Target output.
    centres, alphas, weights : arrays (..., M, N), (..., M), (..., M, D)

    Notes
    -----
    With ``e = y - d`` and ``s_i = sum_j (y_j - d_j)(w_ij - y_j)``:

    * eq. 6: ``dE/dmu_i = alpha_i (x - mu_i) N_i s_i``
    * eq. 7: ``dE/dalpha_i = (N_i / 2)(|x - mu_i|^2 - N / alpha_i) sum_j (d_j - y_j)(w_ij - y_j)``
    * eq. 8: ``dE/dw_ij = (y_j - d_j) N_i``
    """
    n_in = x.shape[-1]
    diff = x[..., None, :] - centres                      # (..., M, N)
    sq = np.sum(diff * diff, axis=-1)                     # (..., M)
    act = _softmax(log_gaussian_exponent(sq, alphas, n_in))  # (..., M)
    y = np.sum(act[..., :, None] * weights, axis=-2)      # (..., D)
    err = y - d                                           # (..., D)
    s = np.sum((weights - y[..., None, :]) * err[..., None, :], axis=-1)   # (..., M)
    g_centres = (alphas * act * s)[..., None] * diff                      # eq. 6
    g_alphas = 0.5 * act * (sq - n_in / alphas) * (-s)                    # eq. 7
    g_weights = act[..., :, None] * err[..., None, :]                     # eq. 8
    return NGnetGradients(g_centres, g_alphas, g_weights, y, act)


def sgd_step(x: np.ndarray, d: np.ndarray, centres: np.ndarray, alphas: np.ndarray,
             weights: np.ndarray, rho: float | np.ndarray, *, alpha_floor: float,
             learn_centres: bool = True, learn_alphas: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """One gradient-descent step of eq. 5, ``theta <- theta - rho dE/dtheta``, in place.

    Every parameter is stepped with the gradients taken at the old parameters.  After the step
    of eq. 7, any alpha_i that fell below ``alpha_floor`` is set to it (nothing in eq. 5 keeps
    alpha positive); the number of units so floored is returned so that it can be reported.

    Parameters
    ----------
    x, d : arrays (..., N), (..., D)
        One sample per network.
    centres, alphas, weights : arrays (..., M, N), (..., M), (..., M, D)
        Updated in place.
    rho : float or array (...)
        Learning coefficient of eq. 5 (one per network if an array).
    alpha_floor : float
        Lower bound kept on every alpha_i.
    learn_centres, learn_alphas : bool
        Whether eqs. 6 and 7 are applied (eq. 8 always is).

    Returns
    -------
    output : array (..., D)
        y(x) before the step.
    floored : array (...) of int
        How many alpha_i hit the floor in this step.
    """
    grads = gradients(x, d, centres, alphas, weights)
    rate = np.asarray(rho, dtype=float)[..., None]        # broadcasts against (..., M)
    if learn_centres:
        centres -= rate[..., None] * grads.centres
    if learn_alphas:
        alphas -= rate * grads.alphas
        low = alphas < alpha_floor
        floored = np.sum(low, axis=-1)
        alphas[low] = alpha_floor
    else:
        floored = np.zeros(alphas.shape[:-1], dtype=int)
    weights -= rate[..., None] * grads.weights
    return grads.output, floored


# ------------------------------------------------------------------------------------ the class
class NGnetStep(NamedTuple):
    """What one gradient step of :meth:`NGnet.update` reports."""

    output: np.ndarray
    """y(x) before the step, (D,)"""
    floored: int
    """how many alpha_i hit the floor in this step"""


class NGnet:
    """A normalized Gaussian network with M units mapping R^N to R^D (eqs. 2-3).

    Parameters
    ----------
    centres : array (M, N)
        Centres mu_i.
    alphas : array (M,)
        Inverse variances alpha_i = sigma_i^-2, all positive.
    weights : array (M, D)
        Output vectors w_i.

    Examples
    --------
    >>> import numpy as np
    >>> net = NGnet.random(n_units=3, input_dim=2, output_dim=1, rng=np.random.default_rng(0))
    >>> net.predict(np.zeros((4, 2))).shape
    (4, 1)

    References
    ----------
    Eqs. 2-8 of Tamakoshi & Ishii (2002).
    """

    def __init__(self, centres, alphas, weights):
        centres = np.array(centres, dtype=float)
        alphas = np.array(alphas, dtype=float)
        weights = np.array(weights, dtype=float)
        if centres.ndim != 2 or centres.shape[0] == 0 or centres.shape[1] == 0:
            raise ValueError(f"centres must have shape (M, N) with M, N > 0, got {centres.shape}")
        m = centres.shape[0]
        if alphas.shape != (m,):
            raise ValueError(f"alphas must have shape ({m},) to match centres, got {alphas.shape}")
        if weights.ndim == 1:
            weights = weights[:, None]
        if weights.ndim != 2 or weights.shape[0] != m or weights.shape[1] == 0:
            raise ValueError(f"weights must have shape ({m}, D), got {weights.shape}")
        for name, arr in (("centres", centres), ("alphas", alphas), ("weights", weights)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if not np.all(alphas > 0):
            raise ValueError("alphas (inverse variances sigma^-2) must all be positive")
        self.centres = centres
        self.alphas = alphas
        self.weights = weights

    # -------------------------------------------------------------------------------- creation
    @classmethod
    def random(cls, n_units: int, input_dim: int, output_dim: int = 1, *,
               rng: np.random.Generator, low: float = -1.0, high: float = 1.0,
               sigma: float = 0.5, weight: float = 0.0) -> "NGnet":
        """Centres uniform in the box [low, high]^N, equal widths ``sigma``, equal weights."""
        for name, v in (("n_units", n_units), ("input_dim", input_dim),
                        ("output_dim", output_dim)):
            check_int(name, v, 1)
        if not sigma > 0:
            raise ValueError(f"sigma must be positive, got {sigma!r}")
        if not high > low:
            raise ValueError(f"high ({high}) must exceed low ({low})")
        centres = rng.uniform(low, high, size=(n_units, input_dim))
        return cls(centres, np.full(n_units, 1.0 / (sigma * sigma)),
                   np.full((n_units, output_dim), float(weight)))

    def copy(self) -> "NGnet":
        return NGnet(self.centres.copy(), self.alphas.copy(), self.weights.copy())

    # ------------------------------------------------------------------------------ properties
    @property
    def n_units(self) -> int:
        return self.centres.shape[0]

    @property
    def input_dim(self) -> int:
        return self.centres.shape[1]

    @property
    def output_dim(self) -> int:
        return self.weights.shape[1]

    @property
    def sigmas(self) -> np.ndarray:
        """Standard deviations sigma_i = alpha_i^-1/2."""
        return 1.0 / np.sqrt(self.alphas)

    # ------------------------------------------------------------------------------ evaluation
    def _inputs(self, x) -> tuple[np.ndarray, bool]:
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.input_dim:
            raise ValueError(f"input must have last dimension {self.input_dim}, got shape "
                             f"{x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("input contains NaN or infinity")
        single = x.ndim == 1
        return (x[None] if single else x.reshape(-1, self.input_dim)), single

    def log_gaussians(self, x) -> np.ndarray:
        """log g_i(x) for inputs (..., N) -> (..., M)."""
        xs, single = self._inputs(x)
        out = log_gaussians(xs, self.centres, self.alphas)
        return out[0] if single else out.reshape(np.shape(x)[:-1] + (self.n_units,))

    def activations(self, x) -> np.ndarray:
        """N_i(x) for inputs (..., N) -> (..., M); rows sum to one."""
        xs, single = self._inputs(x)
        out = activations(xs, self.centres, self.alphas)
        return out[0] if single else out.reshape(np.shape(x)[:-1] + (self.n_units,))

    def predict(self, x) -> np.ndarray:
        """y(x) for inputs (..., N) -> (..., D) (eq. 2)."""
        xs, single = self._inputs(x)
        out = predict(xs, self.centres, self.alphas, self.weights)
        return out[0] if single else out.reshape(np.shape(x)[:-1] + (self.output_dim,))

    __call__ = predict

    def error(self, x, d) -> float:
        """E = |d - y(x)|^2 / 2 of eq. 4 for one sample."""
        x, d = self._sample(x, d)
        y = self.predict(x)
        return 0.5 * float(np.sum((d - y) * (d - y)))

    def _sample(self, x, d):
        x = np.asarray(x, dtype=float)
        d = np.atleast_1d(np.asarray(d, dtype=float))
        if x.shape != (self.input_dim,):
            raise ValueError(f"x must have shape ({self.input_dim},), got {x.shape}")
        if d.shape != (self.output_dim,):
            raise ValueError(f"d must have shape ({self.output_dim},), got {d.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(d))):
            raise ValueError("x and d must be finite")
        return x, d

    def gradients(self, x, d) -> NGnetGradients:
        """Gradients of E for one sample (eqs. 6-8)."""
        x, d = self._sample(x, d)
        return gradients(x, d, self.centres, self.alphas, self.weights)

    def update(self, x, d, rho: float, *, alpha_floor: float = 1e-2, learn_centres: bool = True,
               learn_alphas: bool = True) -> NGnetStep:
        """One gradient step of eq. 5 toward target ``d`` at input ``x``, in place.

        Returns y(x) before the step and the number of units whose alpha hit ``alpha_floor``.
        """
        x, d = self._sample(x, d)
        if not rho > 0:
            raise ValueError(f"rho must be positive, got {rho!r}")
        y, floored = sgd_step(x[None], d[None], self.centres[None], self.alphas[None],
                              self.weights[None], rho, alpha_floor=alpha_floor,
                              learn_centres=learn_centres, learn_alphas=learn_alphas)
        return NGnetStep(y[0], int(floored[0]))

    # ---------------------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, np.ndarray]:
        return {"centres": self.centres.copy(), "alphas": self.alphas.copy(),
                "weights": self.weights.copy()}

    @classmethod
    def from_state_dict(cls, state: dict[str, np.ndarray]) -> "NGnet":
        missing = {"centres", "alphas", "weights"} - set(state)
        if missing:
            raise ValueError(f"NGnet state is missing {sorted(missing)}")
        return cls(state["centres"], state["alphas"], state["weights"])

    def __repr__(self) -> str:
        return (f"NGnet(n_units={self.n_units}, input_dim={self.input_dim}, "
                f"output_dim={self.output_dim})")
