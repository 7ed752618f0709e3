"""The deterministic action of an SB3 MLP actor, evaluated in numpy (no torch call per step).

``model.predict(obs, deterministic=True)`` of an SB3 ``ActorCriticPolicy`` with an MLP actor
(``MlpPolicy`` or its asymmetric one: flatten, ``Linear`` + ``Tanh``/``ReLU``, a Gaussian head) is
``clip(action_net(policy_net(obs)), low, high)``: the Gaussian's mean, clipped to the action
space. :class:`NumpyActor` holds those layers' weights (float32, as torch holds them) and
computes the same function with three small matrix-vector products, which is what a robot
controller would run. It matters for the compute a policy costs per decision: inside an
evaluation loop (PyBullet stepping between two calls) the 256 × 256 ``UCPR-Masts-v1`` clone
costs 0.85 ms per decision through SB3's ``predict`` and 0.084 ms in numpy, normalisation and
clipping included (``benchmarks/bench_policy_compute.py``, 20 test layouts, quiet machine). The
results agree with SB3's to float32 rounding (the products are summed in another order: ~1e-7,
tested), not bit for bit. SAC's and TQC's MLP actors (a tanh-squashed Gaussian head) have
as deterministic action ``tanh`` of the Gaussian's mean scaled to the action bounds, which
:class:`NumpyActor` computes with ``squash="tanh"``. :func:`numpy_actor` returns ``None`` for
any other policy (a CNN, gSDE, a non-Gaussian head, TD3's actor), which then run through SB3.

**The actor file** (:func:`save_actor`, :func:`load_actor`): an actor with its observation
normalisation and spaces, stored as two files that hold no code and are read with no pickle,
so that any framework can write one (an SB3 ``MlpPolicy``, a flax MLP) and
``ucpr evaluate --model FOLDER`` runs it:

- ``actor.json`` (UTF-8 JSON, at most :data:`MAX_ACTOR_JSON_BYTES`)::

      {"format": "ucpr-mlp-actor", "version": 1,   # 2 with "squash"
       "activation": "tanh",                 # or "relu": between layers, not after the last
       "n_layers": 3,                        # Linear layers (1 = a linear actor)
       "observation": {"shape": [26], "low": [...], "high": [...]},
       "action": {"shape": [3], "low": [...], "high": [...]},
       "normalization": {"clip_obs": 10.0, "epsilon": 1e-08} or null,
       "squash": "tanh" or null}             # version 2 only (and required there)

  ``low``/``high``: one number per element (``"inf"``/``"-inf"`` for unbounded); the spaces
  are ``float32`` Boxes, one-dimensional.
- ``actor.npz`` (read with ``allow_pickle=False``, at most :data:`MAX_ACTOR_NPZ_BYTES`):
  ``weight_<k>`` of shape ``(out_k, in_k)`` and ``bias_<k>`` of shape ``(out_k,)``, float32,
  ``k = 0 … n_layers - 1`` (a flax ``Dense`` kernel is ``(in, out)``: store its transpose);
  with normalisation, ``obs_mean`` and ``obs_var`` (float64, the observation's shape).

With ``y = W_n · f(… f(W_1 · z + b_1) …) + b_n`` and
``z = clip((obs - obs_mean) / sqrt(obs_var + epsilon), -clip_obs, clip_obs)`` (``z = obs``
without normalisation), the action is ``clip(y, action.low, action.high)`` (``squash`` null or
absent: a Gaussian's mean, PPO) or ``low + 0.5 · (tanh(y) + 1) · (high - low)`` (``squash``
``"tanh"``: a squashed Gaussian's, SAC/TQC; finite action bounds), as
:class:`ObservationNormalization` and :class:`NumpyActor` compute. A file is written as
version 1 (no ``squash``) unless it squashes, so version-1 readers refuse the squashed ones.
:func:`load_actor` checks every shape, dtype and value (finite weights, ``var >= 0``) and
refuses any other file in one line naming it.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.durable import fsync_path, umask
from ucpr_gym.errors import CliError

__all__ = [
    "ACTIVATIONS",
    "ACTOR_JSON",
    "ACTOR_NPZ",
    "ExportedActor",
    "MAX_ACTOR_JSON_BYTES",
    "MAX_ACTOR_NPZ_BYTES",
    "NumpyActor",
    "ObservationNormalization",
    "has_actor",
    "load_actor",
    "numpy_actor",
    "save_actor",
]

ACTOR_JSON, ACTOR_NPZ = "actor.json", "actor.npz"
FORMAT, VERSIONS = "ucpr-mlp-actor", (1, 2)  # 2: with "squash"
SQUASHES = ("tanh",)
#: Size bounds of the two files (the shipped 256 × 256 actor's npz is ~0.3 MB).
MAX_ACTOR_JSON_BYTES = 1_000_000
MAX_ACTOR_NPZ_BYTES = 64_000_000
#: The activations an actor file may name, as the numpy functions the actor computes.
ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, np.float32(0.0))}
_TORCH_NAMES = {"Tanh": "tanh", "ReLU": "relu"}  # torch.nn class → activation name


@dataclass(frozen=True, eq=False)
class NumpyActor:
    """``y = W_n · f(… f(W_1 · x + b_1) …) + b_n`` with ``f`` the activation, then
    ``clip(y, low, high)`` or, with ``squash="tanh"``, ``low + 0.5 (tanh(y) + 1) (high - low)``
    (SB3's ``unscale_action`` of ``tanh(y)``)."""

    weights: tuple[np.ndarray, ...]  # (out, in) float32, one per Linear layer
    biases: tuple[np.ndarray, ...]
    activation: str  # "tanh" or "relu"
    low: np.ndarray
    high: np.ndarray
    squash: str | None = None  # None or "tanh"

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        f = ACTIVATIONS[self.activation]
        h = np.asarray(obs, dtype=np.float32).reshape(-1)
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = f(w @ h + b)
        y = self.weights[-1] @ h + self.biases[-1]
        if self.squash is None:
            return np.clip(y, self.low, self.high)
        return self.low + 0.5 * (np.tanh(y) + 1.0) * (self.high - self.low)


def _linear_chain(layers: list[Any], head: Any) -> tuple[list[Any], str] | None:
    """The ``Linear`` layers of ``Linear, activation, …, Linear, activation`` followed by the
    ``Linear`` ``head``, and the activation's name; ``None`` for any other stack."""
    from torch import nn  # optional: torch

    linear = [m for m in layers if isinstance(m, nn.Linear)]
    acts = {_TORCH_NAMES.get(type(m).__name__) for m in layers if type(m) is not nn.Linear}
    pattern = [isinstance(m, nn.Linear) for m in layers]
    if pattern != [True, False] * len(linear) or not isinstance(head, nn.Linear):
        return None
    if not acts <= set(ACTIVATIONS) or len(acts) > 1:
        return None
    return [*linear, head], acts.pop() if acts else "tanh"


#: The modules of SB3's and sb3-contrib's squashed-Gaussian actors (SAC, TQC), named rather
#: than imported: sb3-contrib is optional.
_SQUASHED_ACTORS = ("stable_baselines3.sac.policies", "sb3_contrib.tqc.policies")


def numpy_actor(policy: Any, action_space: Any) -> NumpyActor | None:
    """The :class:`NumpyActor` of an SB3 MLP ``ActorCriticPolicy`` (PPO, A2C) or of a SAC/TQC
    MLP actor, or ``None`` if the policy is of another kind (see the module docstring)."""
    from stable_baselines3.common import distributions, torch_layers  # optional: stable_baselines3
    from stable_baselines3.common.policies import ActorCriticPolicy  # optional: stable_baselines3

    if not (
        isinstance(action_space, gym.spaces.Box)
        and len(action_space.shape) == 1
        and isinstance(policy.observation_space, gym.spaces.Box)
        and len(policy.observation_space.shape) == 1
    ):
        return None
    actor, squash, flatten = getattr(policy, "actor", None), "tanh", torch_layers.FlattenExtractor
    if type(policy) is ActorCriticPolicy or isinstance(getattr(policy, "actor_inputs", None), int):
        ok = isinstance(policy.pi_features_extractor, flatten)
        ok = ok and isinstance(policy.action_dist, distributions.DiagGaussianDistribution)
        ok = ok and not policy.squash_output
        chain = _linear_chain(list(policy.mlp_extractor.policy_net), policy.action_net)
        squash = None
    else:
        kind = type(actor)
        ok = kind.__name__ == "Actor" and kind.__module__ in _SQUASHED_ACTORS
        ok = ok and not actor.use_sde and isinstance(actor.features_extractor, flatten)
        ok = ok and isinstance(actor.action_dist, distributions.SquashedDiagGaussianDistribution)
        ok = ok and bool(np.all(np.isfinite(action_space.low) & np.isfinite(action_space.high)))
        chain = _linear_chain(list(actor.latent_pi), actor.mu) if ok else None
    if not ok or chain is None:
        return None
    linear, activation = chain

    def array(t: Any) -> np.ndarray:
        return t.detach().cpu().numpy().astype(np.float32)

    return NumpyActor(
        tuple(array(m.weight) for m in linear),
        tuple(array(m.bias) for m in linear),
        activation,
        action_space.low.astype(np.float32),
        action_space.high.astype(np.float32),
        squash,
    )


@dataclass(frozen=True, eq=False)
class ObservationNormalization:
    """``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` as float32: what
    SB3's ``VecNormalize`` does to an observation once training has frozen it."""

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float = 10.0
    epsilon: float = 1e-8

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        z = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)


@dataclass(frozen=True, eq=False)
class ExportedActor:
    """What an actor file holds: the actor, its observation space's bounds and (when the
    policy was trained on normalised observations) the normalisation."""

    actor: NumpyActor
    observation_low: np.ndarray
    observation_high: np.ndarray
    normalization: ObservationNormalization | None

    @classmethod
    def of(
        cls, actor: NumpyActor, space: Any, normalization: ObservationNormalization | None
    ) -> ExportedActor:
        """``actor`` of a model whose observation space is the Box ``space``."""
        low, high = space.low.astype(np.float32), space.high.astype(np.float32)
        return cls(actor, low, high, normalization)

    @property
    def observation_space(self) -> gym.spaces.Box:
        return gym.spaces.Box(self.observation_low, self.observation_high, dtype=np.float32)

    @property
    def action_space(self) -> gym.spaces.Box:
        return gym.spaces.Box(self.actor.low, self.actor.high, dtype=np.float32)


def has_actor(folder: Path) -> bool:
    """Whether ``folder`` holds an actor file (``actor.json``)."""
    return (Path(folder) / ACTOR_JSON).is_file()


def _bounds(values: np.ndarray) -> list[float | str]:
    return [str(v) if math.isinf(v) else float(v) for v in np.asarray(values, np.float64)]


def save_actor(folder: Path, exported: ExportedActor) -> None:
    """Write ``folder/actor.json`` and ``folder/actor.npz`` (the format of the module
    docstring), each to a temporary name, flushed to disk, then renamed into place."""
    folder = Path(folder)
    actor, norm = exported.actor, exported.normalization
    arrays = {f"weight_{k}": w for k, w in enumerate(actor.weights)}
    arrays |= {f"bias_{k}": b for k, b in enumerate(actor.biases)}
    if norm is not None:
        arrays |= {"obs_mean": norm.mean, "obs_var": norm.var}
    config = {
        "format": FORMAT,
        "version": VERSIONS[actor.squash is not None],
        "activation": actor.activation,
        "n_layers": len(actor.weights),
        "observation": {
            "shape": list(exported.observation_low.shape),
            "low": _bounds(exported.observation_low),
            "high": _bounds(exported.observation_high),
        },
        "action": {
            "shape": list(actor.low.shape),
            "low": _bounds(actor.low),
            "high": _bounds(actor.high),
        },
        "normalization": None
        if norm is None
        else {"clip_obs": float(norm.clip_obs), "epsilon": float(norm.epsilon)},
    } | ({} if actor.squash is None else {"squash": actor.squash})
    staged = []
    try:
        for name in (ACTOR_NPZ, ACTOR_JSON):
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".partial", dir=folder)
            staged.append(tmp)
            with os.fdopen(fd, "wb") as fh:
                if name == ACTOR_NPZ:
                    np.savez(fh, **arrays)
                else:
                    lines = (f" {json.dumps(k)}: {json.dumps(v)}" for k, v in config.items())
                    fh.write(("{\n" + ",\n".join(lines) + "\n}\n").encode())
            os.chmod(tmp, 0o666 & ~umask())  # as open() would create it (mkstemp: 0600)
            fsync_path(tmp)
        for tmp, name in zip(staged, (ACTOR_NPZ, ACTOR_JSON), strict=True):
            os.replace(tmp, folder / name)
        fsync_path(folder)
    finally:
        for tmp in staged:
            Path(tmp).unlink(missing_ok=True)


def _space(raw: Any, what: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(raw, dict) or set(raw) != {"shape", "low", "high"}:
        raise ValueError(f"{what} must be {{shape, low, high}}")
    shape = raw["shape"]
    if not (isinstance(shape, list) and len(shape) == 1 and type(shape[0]) is int):
        raise ValueError(f"{what}.shape must be [n], got {str(shape)[:40]}")
    if not 0 < shape[0] <= 1_000_000:
        raise ValueError(f"{what}.shape {shape} out of range")
    out = []
    for key in ("low", "high"):
        values = raw[key]
        ok = isinstance(values, list) and len(values) == shape[0]
        ok = ok and all(
            v in ("inf", "-inf") or (type(v) in (int, float) and math.isfinite(v)) for v in values
        )
        if not ok:
            raise ValueError(f"{what}.{key} must be {shape[0]} numbers (or 'inf'/'-inf')")
        out.append(np.array([float(v) for v in values], dtype=np.float32))
    if not np.all(out[0] <= out[1]):
        raise ValueError(f"{what}: low > high")
    return out[0], out[1]


def _read_config(file: Path) -> dict[str, Any]:
    if file.stat().st_size > MAX_ACTOR_JSON_BYTES:
        raise ValueError(f"larger than {MAX_ACTOR_JSON_BYTES} bytes")
    config = json.loads(file.read_bytes().decode("utf-8"))
    keys = {"format", "version", "activation", "n_layers", "observation", "action"}
    if not isinstance(config, dict) or not keys <= set(config) or "normalization" not in config:
        raise ValueError(f"not an actor file (needs {sorted(keys | {'normalization'})})")
    if config["format"] != FORMAT or config["version"] not in VERSIONS:
        raise ValueError(f"format must be {FORMAT!r} version 1 or 2")
    if ("squash" in config) != (config["version"] == 2):
        raise ValueError(
            "squash needs version 2" if "squash" in config else "version 2 needs squash"
        )
    if config.get("squash") not in (None, *SQUASHES):
        raise ValueError(f"squash must be null or {SQUASHES[0]!r}")
    if config["activation"] not in ACTIVATIONS:
        raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}")
    n = config["n_layers"]
    if type(n) is not int or not 1 <= n <= 64:
        raise ValueError("n_layers must be an integer in [1, 64]")
    norm = config["normalization"]
    if norm is not None:
        ok = isinstance(norm, dict) and set(norm) == {"clip_obs", "epsilon"}
        ok = ok and all(type(norm[k]) in (int, float) and norm[k] > 0 for k in norm)
        if not ok or not all(math.isfinite(v) for v in norm.values()):
            raise ValueError("normalization must be null or {clip_obs > 0, epsilon > 0}")
    return config


def _read_arrays(file: Path, names: list[str]) -> dict[str, np.ndarray]:
    if file.stat().st_size > MAX_ACTOR_NPZ_BYTES:
        raise ValueError(f"larger than {MAX_ACTOR_NPZ_BYTES} bytes")
    with open(file, "rb") as fh:
        data = np.load(fh, allow_pickle=False)
        if not hasattr(data, "files"):
            raise ValueError("not an .npz archive")
        with data:
            missing = sorted(set(names) - set(data.files))
            if missing:
                raise ValueError(f"missing {missing}")
            return {k: data[k] for k in names}


def load_actor(folder: Path) -> ExportedActor:
    """The actor file of ``folder`` (format in the module docstring), read with no pickle.

    Raises:
        CliError: a missing, oversized or malformed file, or arrays whose shapes do not chain
            from the observation to the action (one line naming the file).
    """
    folder = Path(folder)
    file = folder / ACTOR_JSON
    try:
        config = _read_config(file)
        obs_low, obs_high = _space(config["observation"], "observation")
        act_low, act_high = _space(config["action"], "action")
        squash = config.get("squash")
        if squash is not None and not np.all(np.isfinite(act_low) & np.isfinite(act_high)):
            raise ValueError(f"squash {squash!r} needs finite action bounds")
        n, norm = config["n_layers"], config["normalization"]
        names = [f"{kind}_{k}" for k in range(n) for kind in ("weight", "bias")]
        file = folder / ACTOR_NPZ
        arrays = _read_arrays(file, names + (["obs_mean", "obs_var"] if norm else []))
    except (OSError, ValueError, UnicodeDecodeError) as err:  # json errors are ValueErrors
        reason = " ".join(str(err).split())[:200] or type(err).__name__
        raise CliError(f"{file}: not an actor file ({reason})") from None
    width = obs_low.shape[0]
    for k in range(n):
        w, b = arrays[f"weight_{k}"], arrays[f"bias_{k}"]
        out = act_low.shape[0] if k == n - 1 else w.shape[0]
        good = w.dtype == b.dtype == np.float32 and w.shape == (out, width) and b.shape == (out,)
        if not good or not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
            raise CliError(
                f"{file}: weight_{k}/bias_{k} must be finite float32 of shapes "
                f"({out}, {width})/({out},), got {w.dtype} {w.shape}/{b.dtype} {b.shape}"
            )
        width = out
    normalization = None
    if norm:
        mean, var = arrays["obs_mean"], arrays["obs_var"]
        good = mean.shape == var.shape == obs_low.shape and mean.dtype == var.dtype == np.float64
        if not good or not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var) & (var >= 0))):
            raise CliError(
                f"{file}: obs_mean/obs_var must be finite float64 of shape "
                f"{obs_low.shape} (var >= 0)"
            )
        normalization = ObservationNormalization(mean, var, norm["clip_obs"], norm["epsilon"])
    actor = NumpyActor(
        tuple(arrays[f"weight_{k}"] for k in range(n)),
        tuple(arrays[f"bias_{k}"] for k in range(n)),
        config["activation"],
        act_low,
        act_high,
        squash,
    )
    return ExportedActor(actor, obs_low, obs_high, normalization)
