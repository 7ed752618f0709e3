"""Loading an SB3 ``model.zip`` without unpickling anything from it.

A ``model.zip`` holds ``data`` (JSON), whose entries that JSON cannot express (the policy
class, schedules, spaces, buffers, …) are cloudpickled (``{":serialized:": <base64>}``):
``PPO.load`` unpickles them, and unpickling runs whatever code the file names. SB3's
``load(..., custom_objects=…)`` does not deserialise an entry it is given, so
:func:`load_model` reads ``data`` once, rebuilds every serialised entry from what the project
knows and passes them all, and refuses (one line, naming the entry) a zip with a serialised
entry it cannot rebuild. The weights (``*.pth``) are read by ``torch.load(weights_only=True)``
(tensors and plain containers only), as SB3 always does. What each entry becomes:

- ``policy_class``: the algorithm's own policy class (``policy_aliases``, and for PPO the
  project's asymmetric actor-critic) whose module and docstring the entry's readable fields
  name; none or two → refused.
- ``policy_kwargs``: the entry's readable fields; a class in them must be one of
  :data:`~ucpr_gym.training.sb3.factory.ACTIVATIONS`' ``torch.nn`` classes, a
  ``torch.optim`` optimiser or the project's history encoder, else refused.
- ``observation_space``, ``action_space``: a float ``Box`` rebuilt from the readable shape,
  dtype and bounds; ``reference`` (the env's) is used when it agrees to float32 rounding.
  Other spaces are refused.
- ``learning_rate``, ``lr_schedule``, ``clip_range``, ``clip_range_vf``, ``train_freq``,
  ``target_entropy``: a constant from the readable ``ConstantSchedule(val=…)``, else the
  run's recorded hyperparameters (``config.yml``'s ``hyperparams``, schedules such as
  ``lin_3e-4`` resolved as training does), else the algorithm's default — what the run was
  built with. Without a ``config.yml``, a zip that needs one is refused for training
  (``--resume``); for evaluation they are never used.
- ``rollout_buffer_class``, ``replay_buffer_class``: ``None``, so SB3 picks its default
  (what the project's runs use).
- ``_last_obs``, ``_last_episode_starts``, ``_last_original_obs``: ``None`` (SB3 resets the
  env before training on). RecurrentPPO's rollout LSTM states (``_last_lstm_states``) are not
  in the zip (sb3-contrib leaves them out): a resumed run starts them from zeros, as a new one.
- ``ep_info_buffer``, ``ep_success_buffer``: ``None`` (a resumed run's logged episode means
  start a new window; training itself is unchanged).
- ``action_noise``: a ``NormalActionNoise`` from its readable mean and σ; ``None`` for
  evaluation.

A ``data`` larger than :data:`MAX_DATA_BYTES` or a zip larger than :data:`MAX_ZIP_BYTES` is
refused before it is parsed. :func:`export_actor` turns a run folder's model.zip (SB3's, or
SBX's when trusted) into the actor file (:mod:`~ucpr_gym.training.sb3.numpy_actor`) that
evaluation runs without SB3 and without unpickling.
"""

from __future__ import annotations

import inspect
import io
import json
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from ucpr_gym.config_io import ConfigError
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.pretrained import read_run_config
from ucpr_gym.training.options.actor_inputs import deployable
from ucpr_gym.training.sb3.factory import ACTIVATIONS, schedule
from ucpr_gym.training.sb3.normalization import observation_normalization, read_normalization
from ucpr_gym.training.sb3.numpy_actor import ExportedActor, numpy_actor, save_actor
from ucpr_gym.training.sbx.loading import load_sbx_model

__all__ = [
    "MAX_DATA_BYTES",
    "MAX_ZIP_BYTES",
    "export_actor",
    "load_model",
    "rebuilt_entries",
    "zip_data",
]

MAX_ZIP_BYTES = 512_000_000
MAX_DATA_BYTES = 16_000_000
_FROM_CONFIG = (
    "learning_rate",
    "lr_schedule",
    "clip_range",
    "clip_range_vf",
    "train_freq",
    "target_entropy",
)
_NONE = (
    "rollout_buffer_class",
    "replay_buffer_class",
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
)
_CONSTANT = re.compile(r"^ConstantSchedule\(val=([-+0-9.eE]+|inf)\)$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf)")


class _Refused(ValueError):
    """An entry of ``data`` that cannot be rebuilt without unpickling it."""


def zip_data(raw: bytes) -> dict[str, Any]:
    """The ``data`` entry of a model.zip's bytes, parsed as JSON (nothing deserialised)."""
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        if "data" not in archive.namelist():
            raise ValueError("no 'data' entry")
        if archive.getinfo("data").file_size > MAX_DATA_BYTES:
            raise ValueError(f"its 'data' is larger than {MAX_DATA_BYTES} bytes")
        data = json.loads(archive.read("data").decode("utf-8"))
    if not isinstance(data, dict):
        raise ValueError("its 'data' is not a JSON object")
    return data


def _serialized(entry: Any) -> bool:
    return isinstance(entry, dict) and ":serialized:" in entry


def _policy_class(cls: type, entry: dict[str, Any]) -> type:
    fields = set(entry) - {":type:", ":serialized:"}
    classes = list(dict.fromkeys(cls.policy_aliases.values())) + _project_policies(cls)
    named = [
        c
        for c in classes
        if vars(c).get("__module__") == entry.get("__module__")
        and vars(c).get("__doc__") == entry.get("__doc__")
    ]
    if len(named) > 1:
        named = [c for c in named if set(vars(c)) == fields]
    if len(named) != 1:
        names = ", ".join(sorted(cls.policy_aliases))
        raise _Refused(f"policy_class is not one of {cls.__name__}'s policies ({names})")
    return named[0]


def _project_policies(cls: type) -> list[type]:
    """The project's own policy classes ``cls`` trains (PPO: the asymmetric actor-critic)."""
    from stable_baselines3.common.policies import ActorCriticPolicy  # optional: stable_baselines3

    if ActorCriticPolicy not in cls.policy_aliases.values():
        return []
    from ucpr_gym.training.options.asymmetric_policy import (  # optional: stable_baselines3
        AsymmetricActorCriticPolicy,
    )

    return [AsymmetricActorCriticPolicy]


def _classes() -> dict[str, type]:
    import torch  # optional: torch

    known = [getattr(torch.nn, name) for name in ACTIVATIONS.values()]
    known += [torch.optim.Adam, torch.optim.AdamW, torch.optim.RMSprop, torch.optim.SGD]
    from ucpr_gym.training.options.history_encoder import (  # optional: torch
        HistoryConv1dExtractor,
    )

    known.append(
        HistoryConv1dExtractor
    )  # the project's own (policy_kwargs.features_extractor_class)
    return {str(c): c for c in known}


def _policy_kwargs(entry: dict[str, Any]) -> dict[str, Any]:
    classes, out = _classes(), {}
    for key, value in entry.items():
        if key in (":type:", ":serialized:"):
            continue
        if isinstance(value, str) and value.startswith("<"):
            if value not in classes:
                raise _Refused(f"policy_kwargs.{key} is {value[:80]}, not a known class")
            out[key] = classes[value]
        else:
            out[key] = value
    if entry.get(":type:") != str(dict):
        raise _Refused("policy_kwargs is not a dict")
    return out


def _numbers(text: Any, n: int, what: str) -> np.ndarray:
    if not isinstance(text, str) or "..." in text:
        raise _Refused(f"{what} is not readable")
    values = _NUMBER.findall(text.replace("[", " ").replace("]", " "))
    if len(values) != n:
        raise _Refused(f"{what} holds {len(values)} numbers, not {n}")
    return np.array([float(v) for v in values])


def _box(entry: dict[str, Any], reference: Any, what: str) -> Any:
    shape, dtype = entry.get("_shape"), entry.get("dtype")
    box = entry.get(":type:") == str(Box)
    if not (box and isinstance(shape, list) and all(type(k) is int and k > 0 for k in shape)):
        raise _Refused(f"{what} is not a Box with a readable shape")
    if dtype not in ("float32", "float64"):
        raise _Refused(f"{what} has dtype {str(dtype)[:20]}, not float32/float64")
    n = int(np.prod(shape))
    if n > 1_000_000:
        raise _Refused(f"{what} has {n} elements")
    low = _numbers(entry.get("low"), n, f"{what}.low").reshape(shape).astype(dtype)
    high = _numbers(entry.get("high"), n, f"{what}.high").reshape(shape).astype(dtype)
    if (
        isinstance(reference, Box)
        and reference.shape == tuple(shape)
        and reference.dtype == np.dtype(dtype)
        and np.allclose(reference.low, low, rtol=1e-6, atol=0)
        and np.allclose(reference.high, high, rtol=1e-6, atol=0)
    ):
        return reference
    return Box(low, high, tuple(shape), dtype=dtype)


def _from_config(
    cls: type, key: str, entry: Any, hyperparams: dict[str, Any] | None, training: bool
) -> Any:
    readable = entry.get("value_schedule") if isinstance(entry, dict) else None
    constant = _CONSTANT.match(readable) if isinstance(readable, str) else None
    if constant is not None:
        return float(constant[1])
    name = "learning_rate" if key == "lr_schedule" else key
    if hyperparams is None and training:
        raise _Refused(f"{key} needs the run's config.yml beside the model")
    if hyperparams is not None and name in hyperparams:
        value = hyperparams[name]
        return tuple(value) if isinstance(value, list) else schedule(value, f"config.yml: {name}")
    default = inspect.signature(cls.__init__).parameters.get(name)
    if default is None or default.default is inspect.Parameter.empty:
        raise _Refused(f"{key}: {cls.__name__} has no default")
    return default.default


def _action_noise(entry: dict[str, Any], training: bool) -> Any:
    from stable_baselines3.common.noise import NormalActionNoise  # optional: stable_baselines3

    if not training:
        return None
    if entry.get(":type:") != str(NormalActionNoise):
        raise _Refused("action_noise is not a NormalActionNoise")
    mu, sigma = entry.get("_mu"), entry.get("_sigma")
    n = len(_NUMBER.findall(str(mu)))
    return NormalActionNoise(_numbers(mu, n, "action_noise._mu"), _numbers(sigma, n, "sigma"))


def rebuilt_entries(
    cls: type,
    data: dict[str, Any],
    spaces: tuple[Any, Any] = (None, None),
    hyperparams: dict[str, Any] | None = None,
    training: bool = False,
) -> dict[str, Any]:
    """``custom_objects`` for every serialised entry of ``data`` (see the module docstring).

    Raises:
        ValueError: an entry that cannot be rebuilt (the message names it).
    """
    out: dict[str, Any] = {}
    for key, entry in data.items():
        if not _serialized(entry):
            continue
        if key == "policy_class":
            out[key] = _policy_class(cls, entry)
        elif key == "policy_kwargs":
            out[key] = _policy_kwargs(entry)
        elif key in ("observation_space", "action_space"):
            out[key] = _box(entry, spaces[key == "action_space"], key)
        elif key in _FROM_CONFIG:
            out[key] = _from_config(cls, key, entry, hyperparams, training)
        elif key in _NONE:
            out[key] = None
        elif key == "action_noise":
            out[key] = _action_noise(entry, training)
        else:
            kind = str(entry.get(":type:", "?"))[:80]
            raise _Refused(f"entry {key!r} ({kind}) is pickled and not one the project rebuilds")
    return out


def load_model(
    cls: type,
    path: Path,
    env: Any = None,
    spaces: tuple[Any, Any] = (None, None),
    hyperparams: dict[str, Any] | None = None,
    training: bool = False,
    device: str = "cpu",
) -> Any:
    """``cls.load(path, env, device=device)`` with nothing unpickled from the file.

    ``spaces``: the (observation, action) spaces the model should have (the env's), used for
    the rebuilt spaces that agree with them. ``hyperparams``: the run's recorded
    hyperparameters (``config.yml``), ``None`` when it has none. ``training``: the model
    will train on (``--resume``), so entries that only training uses must be rebuilt exactly.
    ``device``: torch's (``"auto"``: the GPU if there is one, as a new model's default).

    Raises:
        CliError: a file that is too large, not a model.zip, or holds a pickled entry that
            cannot be rebuilt (one line naming the file and the entry).
        Exception: whatever SB3 raises on a zip whose weights do not fit (the callers
            report it).
    """
    path = Path(path)
    try:
        if path.stat().st_size > MAX_ZIP_BYTES:
            raise _Refused(f"larger than {MAX_ZIP_BYTES} bytes")
        raw = path.read_bytes()
        custom = rebuilt_entries(cls, zip_data(raw), spaces, hyperparams, training)
    except OSError as err:
        raise CliError(f"{path}: cannot be read ({err.strerror or type(err).__name__})") from None
    except (ValueError, zipfile.BadZipFile) as err:  # UnicodeDecodeError is a ValueError
        reason = " ".join(str(err).split())[:200] or type(err).__name__
        raise CliError(f"{path}: not a model.zip loadable without unpickling ({reason})") from None
    return cls.load(io.BytesIO(raw), env=env, device=device, custom_objects=custom)


def export_actor(folder: Path, algo_cls: type, framework: str = "sb3") -> ExportedActor:
    """Write the actor file (``actor.json`` + ``actor.npz``) of the run folder ``folder``
    from its ``model.zip`` and normalisation statistics, and return it. The zip is loaded by
    :func:`load_model` (``framework="sb3"``), or by SBX's own load, which unpickles
    (``"sbx"``: only with ``UCPR_TRUST_MODEL_PICKLES=1``,
    :func:`~ucpr_gym.training.sbx.loading.load_sbx_model`).

    Raises:
        CliError: the zip cannot be loaded (without unpickling, or untrusted), or its policy
            is not an MLP actor the actor file expresses
            (:func:`~ucpr_gym.training.sb3.numpy_actor.numpy_actor`,
            :func:`~ucpr_gym.training.sbx.numpy_actor.sbx_numpy_actor`: a CNN, a non-Gaussian
            head, TD3 or CrossQ actors and RecurrentPPO's LSTM keep their model.zip); nothing
            is written then.
    """
    folder = Path(folder)
    try:
        cfg = read_run_config(folder / "config.yml")
    except ConfigError as err:
        raise CliError(str(err)) from None
    hyper = cfg.get("hyperparams") if isinstance(cfg.get("hyperparams"), dict) else None
    if framework == "sbx":
        from ucpr_gym.training.sbx.numpy_actor import sbx_numpy_actor  # optional: sbx

        model = load_sbx_model(algo_cls, folder / "model.zip")
        actor = sbx_numpy_actor(model.policy, model.action_space)
    else:
        model = load_model(algo_cls, folder / "model.zip", hyperparams=hyper)
        if hasattr(model.policy, "lstm_actor"):  # RecurrentPPO's: a state an MLP file lacks
            raise CliError(
                f"{folder / 'model.zip'}: its policy ({type(model.policy).__name__}) is "
                "recurrent (an LSTM, whose state the actor file cannot hold); it keeps its "
                "model.zip, which ucpr evaluate runs"
            )
        actor = numpy_actor(model.policy, model.action_space)
    if actor is None:
        raise CliError(
            f"{folder / 'model.zip'}: its policy ({type(model.policy).__name__}) is not an MLP "
            "actor the actor file expresses (a Gaussian's mean, plain or tanh-squashed); "
            "it keeps its model.zip"
        )
    norm = observation_normalization(read_normalization(folder))
    exported = ExportedActor.of(actor, model.observation_space, norm)
    exported = deployable(exported, getattr(model.policy, "actor_inputs", None))
    save_actor(folder, exported)
    return exported
