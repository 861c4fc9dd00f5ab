"""A store of trained ablations on disk, so that the chapters of the book share trained chasers.

The first chapter that needs an ablation computes it
(:func:`chasebook.study.experiments.annealing_ablation`), later ones load it.  Entries are ordinary
:func:`chasebook.learning.io.save_result` files in a folder named by a hash of everything the
result depends on.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from chasebook.base.config import ChaseConfig
from chasebook.base.version import __version__
from chasebook.learning.io import load_result, save_result
from chasebook.study.experiments import AblationResult, annealing_ablation

__all__ = ["cached_ablation", "cache_key"]


def cache_key(config: ChaseConfig, trials: int, n_episodes, seed: int) -> str:
    """The name of an ablation's entry: a hash of its arguments, the package version and the
    package's source files."""
    digest = hashlib.sha256(f"{config.to_json()}|{trials}|{n_episodes}|{seed}|{__version__}"
                            .encode())
    # the package's own source: any change to the algorithm invalidates cached runs
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cached_ablation(config: ChaseConfig, trials: int = 5, *, n_episodes: int | None = None,
                    seed: int = 0, cache_dir=None, workers: int | None = None,
                    progress: bool = False) -> AblationResult:
    """:func:`annealing_ablation`, stored under ``cache_dir`` and reused when asked again.

    The chapters of the book share trained chasers this way: the first chapter that needs an
    ablation computes it, later ones load it.  The key hashes the configuration, the budget,
    the seed, the package version and the package's source files; files are ordinary
    :func:`chasebook.learning.io.save_result` outputs.  ``cache_dir=None`` disables the cache.
    """
    if cache_dir is None:
        return annealing_ablation(config, trials, n_episodes=n_episodes, seed=seed,
                                  workers=workers, progress=progress)
    folder = Path(cache_dir) / f"ablation-{cache_key(config, trials, n_episodes, seed)}"
    names = [f"{arm}_{k}.npz" for arm in ("annealed", "constant") for k in range(trials)]
    if folder.is_dir() and all((folder / n).is_file() for n in names):
        try:
            runs = [load_result(folder / n) for n in names]
            return AblationResult(config=config, annealed=runs[:trials],
                                  constant=runs[trials:])
        except ValueError:
            pass  # a damaged cache entry is recomputed
    result = annealing_ablation(config, trials, n_episodes=n_episodes, seed=seed,
                                workers=workers, progress=progress)
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(trials):
        save_result(folder / f"annealed_{k}.npz", result.annealed[k])
        save_result(folder / f"constant_{k}.npz", result.constant[k])
    return result
