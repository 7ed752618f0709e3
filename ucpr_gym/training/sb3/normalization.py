"""VecNormalize statistics of a run folder, saved and loaded without running code from a file.

SB3 saves ``VecNormalize`` as a pickle (``vecnormalize.pkl``), and unpickling a file can run
any code. A run folder therefore also holds the statistics as plain arrays,
``vecnormalize.npz`` (read with ``allow_pickle=False``), and loading prefers it. An older
folder with only the pickle is read by a restricted unpickler that builds nothing but the
classes SB3's pickle of a ``VecNormalize`` needs (:data:`ALLOWED_CLASSES`) and refuses the
file otherwise. It also bounds what those classes allocate: a saved ``VecNormalize`` rebuilds
its objects from their state and never calls the classes ``VecNormalize``,
``RunningMeanStd`` or ``Box`` (which allocate arrays of any shape the arguments name: a
127-byte pickle can ask for gigabytes), so such a call is refused; every array it builds holds
at most :data:`MAX_PICKLED_BYTES` and every dtype at most :data:`MAX_ITEMSIZE` bytes. A pickled
``numpy.random`` generator (an observation space's, in a native vec env's pickle) is read and
discarded: nothing is built from it.
(``model.zip`` is loaded without unpickling by :mod:`~ucpr_gym.training.sb3.model_zip`.)
"""

from __future__ import annotations

import io
import math
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from ucpr_gym.config_io import short_repr
from ucpr_gym.durable import naming_file
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.numpy_actor import ObservationNormalization

__all__ = [
    "ALLOWED_CLASSES",
    "MAX_ITEMSIZE",
    "MAX_PICKLED_BYTES",
    "NPZ_NAME",
    "PKL_NAME",
    "NormStats",
    "fit_obs_statistics",
    "observation_normalization",
    "read_normalization",
    "read_normalization_file",
    "save_normalization",
    "stats_of",
    "vec_normalize",
]

PKL_NAME = "vecnormalize.pkl"
NPZ_NAME = "vecnormalize.npz"

#: (module, name) of every class the restricted unpickler may build: what SB3's pickle of a
#: VecNormalize of a Box observation space refers to (numpy 1.x and 2.x module names).
ALLOWED_CLASSES = frozenset(
    {
        ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
        ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
        ("gymnasium.spaces.box", "Box"),
        ("numpy", "ndarray"),
        ("numpy", "dtype"),
        ("numpy._core.multiarray", "_reconstruct"),
        ("numpy._core.multiarray", "scalar"),
        ("numpy.core.multiarray", "_reconstruct"),
        ("numpy.core.multiarray", "scalar"),
        *(("numpy.random._pickle", name) for name in ("__generator_ctor", "__bit_generator_ctor")),
        ("numpy.random.bit_generator", "SeedSequence"),
        ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
        *(
            (f"numpy.random._{module}", name)
            for module, names in (("mt19937", ("MT19937",)), ("pcg64", ("PCG64", "PCG64DXSM")))
            for name in names
        ),
        ("numpy.random._philox", "Philox"),
        ("numpy.random._sfc64", "SFC64"),
    }
)


@dataclass(frozen=True)
class NormStats:
    """What ``VecNormalize`` needs to normalise as it did in training."""

    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    ret_mean: float
    ret_var: float
    ret_count: float
    clip_obs: float
    clip_reward: float
    gamma: float
    epsilon: float
    norm_obs: bool
    norm_reward: bool


#: Largest array the restricted unpickler builds (an observation's statistics take ~1 kB).
MAX_PICKLED_BYTES = 1 << 24
#: Largest dtype it builds (a float64 is 8 bytes; a sub-array dtype can name any size).
MAX_ITEMSIZE = 64


def _check_array(shape: Any, dtype: Any) -> None:
    """Refuse an array of ``shape`` and ``dtype`` above MAX_PICKLED_BYTES, before building it."""
    dims = shape if isinstance(shape, (tuple, list)) else (shape,)
    if not all(isinstance(d, int) for d in dims):
        return  # not a shape: numpy refuses it
    size = np.dtype(dtype).itemsize if dtype is not None else 8
    total = math.prod(max(d, 0) for d in dims) * size
    if total > MAX_PICKLED_BYTES:
        raise pickle.UnpicklingError(
            f"an array of shape {short_repr(tuple(dims), 60)} ({total:.3g} bytes) is larger "
            f"than {MAX_PICKLED_BYTES} bytes"
        )


def _bounded_dtype(*args: Any) -> np.dtype:
    dtype = np.dtype(*args)
    if dtype.itemsize > MAX_ITEMSIZE:
        raise pickle.UnpicklingError(
            f"a dtype of {dtype.itemsize} bytes is larger than {MAX_ITEMSIZE} bytes"
        )
    return dtype


def _bounded_ndarray(shape: Any, dtype: Any = float, *args: Any, **kwargs: Any) -> np.ndarray:
    _check_array(shape, dtype)
    return np.ndarray(shape, dtype, *args, **kwargs)


def _refuse_calls(cls: type) -> type:
    """A subclass of ``cls`` that unpickling can rebuild from its state (NEWOBJ, BUILD) but
    not construct by a call (REDUCE), which would run ``cls.__init__`` on the file's values."""

    def init(self: Any, *args: Any, **kwargs: Any) -> None:
        raise pickle.UnpicklingError(
            f"calls {cls.__name__}(...), which a saved VecNormalize never does"
        )

    return type(cls.__name__, (cls,), {"__init__": init, "__module__": __name__})


def _allowed_objects(find_class: Any) -> dict[tuple[str, str], Any]:
    """What :data:`ALLOWED_CLASSES` resolve to in the restricted unpickler (``find_class``:
    the plain lookup): the classes as call-refusing subclasses, numpy's constructors with
    their sizes bounded."""
    from stable_baselines3.common.running_mean_std import (
        RunningMeanStd,
    )  # optional: stable_baselines3
    from stable_baselines3.common.vec_env import VecNormalize  # optional: stable_baselines3

    out: dict[tuple[str, str], Any] = {
        ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"): VecNormalize,
        ("stable_baselines3.common.running_mean_std", "RunningMeanStd"): RunningMeanStd,
        ("gymnasium.spaces.box", "Box"): Box,
    }
    out = {key: _refuse_calls(cls) for key, cls in out.items()}
    out[("numpy", "ndarray")] = _bounded_ndarray
    out[("numpy", "dtype")] = _bounded_dtype
    for module, name in ALLOWED_CLASSES:
        if name == "_reconstruct":
            real = find_class(module, name)

            def reconstruct(subtype: Any, shape: Any, dtype: Any, real: Any = real) -> Any:
                if subtype is not _bounded_ndarray:
                    raise pickle.UnpicklingError("rebuilds an array that is not a numpy.ndarray")
                _check_array(shape, dtype)
                return real(np.ndarray, shape, dtype)

            out[(module, name)] = reconstruct
        elif name == "scalar":  # its bytes are the file's: bounded by its size
            out[(module, name)] = find_class(module, name)
        elif module.startswith("numpy.random."):
            out[(module, name)] = _Discarded
    return out


class _Discarded:
    """What the restricted unpickler makes of a pickled ``numpy.random`` generator (the seeded
    random generator of an observation space, in a native vec env's pickle): nothing is built
    from its arguments or state, since the statistics do not need it."""

    def __init__(self, *args: Any, **kwargs: Any):
        pass

    def __setstate__(self, state: Any) -> None:
        pass


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in ALLOWED_CLASSES:
            raise pickle.UnpicklingError(f"refers to {module}.{name}, which is not allowed")
        if not hasattr(self, "_objects"):
            self._objects = _allowed_objects(super().find_class)
        return self._objects[(module, name)]


def fit_obs_statistics(norm: Any, obs: np.ndarray, std_floor: float = 0.0) -> None:
    """Set ``norm.obs_rms`` to the mean and variance of the samples ``obs`` (n, d), as a
    VecNormalize that had seen exactly them would hold, each entry's std floored at
    ``std_floor`` (``ucpr imitate --obs-std-floor``: an entry the data hardly vary must not
    turn small deviations into inputs of many σ)."""
    norm.obs_rms.mean = obs.mean(axis=0).astype(np.float64)
    norm.obs_rms.var = np.maximum(obs.var(axis=0), std_floor**2).astype(np.float64)
    norm.obs_rms.count = float(len(obs))


def stats_of(norm: Any) -> NormStats:
    """The statistics of a ``VecNormalize`` (Box observations)."""
    from stable_baselines3.common.running_mean_std import (
        RunningMeanStd,
    )  # optional: stable_baselines3

    if not isinstance(norm.obs_rms, RunningMeanStd):
        raise CliError("VecNormalize statistics: only Box observation spaces are supported")
    return NormStats(
        obs_mean=np.asarray(norm.obs_rms.mean, dtype=np.float64),
        obs_var=np.asarray(norm.obs_rms.var, dtype=np.float64),
        obs_count=float(norm.obs_rms.count),
        ret_mean=float(np.asarray(norm.ret_rms.mean).reshape(())),
        ret_var=float(np.asarray(norm.ret_rms.var).reshape(())),
        ret_count=float(norm.ret_rms.count),
        clip_obs=float(norm.clip_obs),
        clip_reward=float(norm.clip_reward),
        gamma=float(norm.gamma),
        epsilon=float(norm.epsilon),
        norm_obs=bool(norm.norm_obs),
        norm_reward=bool(norm.norm_reward),
    )


def save_normalization(norm: Any, folder: Path) -> None:
    """Write ``folder/vecnormalize.pkl`` (SB3's format, for SB3 tools) and
    ``folder/vecnormalize.npz`` (the same statistics as arrays)."""
    folder = Path(folder)
    stats = stats_of(norm)
    with naming_file(folder / PKL_NAME):
        norm.save(str(folder / PKL_NAME))
    with naming_file(folder / NPZ_NAME), open(folder / NPZ_NAME, "wb") as fh:
        np.savez(fh, **{k: np.asarray(v) for k, v in stats.__dict__.items()})


def _from_npz(file: Path) -> NormStats:
    with open(file, "rb") as fh:
        data = np.load(fh, allow_pickle=False)
        if not hasattr(data, "files"):
            raise ValueError("not an .npz archive")
        with data:
            missing = sorted(set(NormStats.__dataclass_fields__) - set(data.files))
            if missing:
                raise ValueError(f"missing {missing}")
            values = {k: data[k] for k in NormStats.__dataclass_fields__}
    arrays = {"obs_mean", "obs_var"}
    flags = {"norm_obs", "norm_reward"}
    return NormStats(
        **{
            k: (
                np.asarray(v, dtype=np.float64)
                if k in arrays
                else bool(v.reshape(()))
                if k in flags
                else float(v.reshape(()))
            )
            for k, v in values.items()
        }
    )


def _from_pickle(file: Path) -> NormStats:
    from stable_baselines3.common.vec_env import VecNormalize  # optional: stable_baselines3

    norm = _RestrictedUnpickler(io.BytesIO(file.read_bytes())).load()
    if not isinstance(norm, VecNormalize):
        raise ValueError(f"holds a {type(norm).__name__}, not a VecNormalize")
    return stats_of(norm)


def read_normalization(folder: Path) -> NormStats | None:
    """The statistics saved in run folder ``folder`` (None if it has none): from
    ``vecnormalize.npz`` if present, else from ``vecnormalize.pkl`` by the restricted
    unpickler. A file that is not such statistics raises :class:`CliError` (one line)."""
    folder = Path(folder)
    npz, pkl = folder / NPZ_NAME, folder / PKL_NAME
    file = npz if npz.is_file() else pkl if pkl.is_file() else None
    return None if file is None else read_normalization_file(file)


def read_normalization_file(file: Path) -> NormStats:
    """The statistics of one file: an ``.npz`` read with ``allow_pickle=False``, any other
    name (an SB3 pickle, as a checkpoint's ``model_vecnormalize_<k>_steps.pkl``) by the
    restricted unpickler. A file that is not such statistics raises :class:`CliError`."""
    file = Path(file)
    try:
        stats = _from_npz(file) if file.suffix == ".npz" else _from_pickle(file)
    except CliError:
        raise
    except Exception as err:  # a damaged or crafted file: whatever the parser raised
        reason = " ".join(str(err).split())[:200] or type(err).__name__
        raise CliError(f"{file}: not VecNormalize statistics ({reason})") from None
    good = (
        stats.obs_mean.ndim >= 1
        and stats.obs_mean.shape == stats.obs_var.shape
        and np.all(np.isfinite(stats.obs_mean))
        and np.all(np.isfinite(stats.obs_var))
        and np.all(stats.obs_var >= 0)
    )
    if not good:
        raise CliError(f"{file}: not VecNormalize statistics (bad observation mean/variance)")
    return stats


def observation_normalization(stats: NormStats | None) -> ObservationNormalization | None:
    """What ``stats`` does to an observation at evaluation (``None``: observations are not
    normalised)."""
    if stats is None or not stats.norm_obs:
        return None
    return ObservationNormalization(stats.obs_mean, stats.obs_var, stats.clip_obs, stats.epsilon)


def vec_normalize(venv: Any, stats: NormStats, training: bool = True) -> Any:
    """``VecNormalize(venv)`` carrying ``stats`` (as ``VecNormalize.load`` would); a venv whose
    observations have another shape raises :class:`CliError`."""
    from stable_baselines3.common.vec_env import VecNormalize  # optional: stable_baselines3

    shape = venv.observation_space.shape
    if stats.obs_mean.shape != shape:
        raise CliError(
            f"VecNormalize statistics are for observations of shape {stats.obs_mean.shape}, "
            f"but the env's are {shape} (a run of another env?)"
        )
    norm = VecNormalize(
        venv,
        training=training,
        norm_obs=stats.norm_obs,
        norm_reward=stats.norm_reward,
        clip_obs=stats.clip_obs,
        clip_reward=stats.clip_reward,
        gamma=stats.gamma,
        epsilon=stats.epsilon,
    )
    norm.obs_rms.mean, norm.obs_rms.var = stats.obs_mean.copy(), stats.obs_var.copy()
    norm.obs_rms.count = stats.obs_count
    norm.ret_rms.mean = np.array(stats.ret_mean, dtype=np.float64)
    norm.ret_rms.var = np.array(stats.ret_var, dtype=np.float64)
    norm.ret_rms.count = stats.ret_count
    return norm
