"""One page per registered env id, from its class docstring and a constructed env.

The class docstring is the env's specification in Gymnasium's sections (Description, Action
Space, Observation Space, Rewards, Starting State, Episode End, Arguments, Version History;
docs/design.md §3). :func:`env_page` renders it as Markdown with its Sphinx roles as
cross-references to the API reference, and adds what only a constructed env knows: the spaces'
shapes and bounds, the horizon, the render rate, and a table of every observation entry
(index, name, group, scale, bounds) from ``observation_names`` and ``observation_slices``,
the layout the observation code itself writes. The scale of a group is the last column of
the docstring's group table; a group the table does not name is an error, so a page never
shows an undocumented observation entry.
"""

from __future__ import annotations

import inspect
import re
import sys
import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import ucpr_gym
from docsgen.roles import rewrite_roles

__all__ = ["SECTIONS", "env_page", "env_page_path", "group_scales", "observation_rows"]

#: The docstring sections of Gymnasium's env-page template, in their order.
SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)


def env_page_path(env_id: str) -> str:
    """The page of ``env_id`` under docs/, e.g. ``envs/UCPR-Masts-v1.md``."""
    return f"envs/{env_id}.md"


def _sections(doc: str) -> tuple[str, dict[str, str]]:
    """The docstring's summary (before the first ``## ``) and its sections by title."""
    parts = re.split(r"^## (.+)$", doc, flags=re.MULTILINE)
    summary, found = parts[0].strip(), {}
    for title, body in zip(parts[1::2], parts[2::2], strict=True):
        found[title.strip()] = body.strip()
    return summary, found


def group_scales(observation_section: str) -> list[tuple[re.Pattern[str], str]]:
    """(group pattern, scale) of each row of the section's group table.

    A row's first cell names one or more groups (``p``, ``lookahead_<h>s``); ``<...>`` stands
    for any text. The scale is the row's last cell.
    """
    rows = []
    for line in observation_section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.lstrip().startswith("|") or len(cells) < 2 or set(cells[0]) <= set("-: "):
            continue
        for name in re.findall(r"``([^`]+)``", cells[0]):
            pattern = re.escape(name).replace(r"\<", "<").replace(r"\>", ">")
            pattern = re.sub(r"<[^>]*>", ".+", pattern)
            rows.append((re.compile(rf"^{pattern}$"), cells[-1]))
    return rows


def observation_rows(env: gym.Env, observation_section: str) -> list[tuple[str, ...]]:
    """Index, name, group, scale, low and high of every observation entry of ``env``."""
    base = env.unwrapped
    names, slices = base.observation_names, base.observation_slices
    space = env.observation_space
    if len(names) != space.shape[0]:
        raise ValueError(f"{len(names)} observation names for a space of shape {space.shape}")
    scales = group_scales(observation_section)
    rows = []
    for group, where in slices.items():
        found = [scale for pattern, scale in scales if pattern.match(group)]
        if not found:
            raise ValueError(f"observation group {group!r} is not in the docstring's table")
        for i in range(where.start, where.stop):
            low, high = (f"{float(bound[i]):g}" for bound in (space.low, space.high))
            rows.append((str(i), f"`{names[i]}`", f"`{group}`", found[0], low, high))
    return rows


def _resolver(cls: type) -> Callable[[str], str | None]:
    """A name of ``cls``'s scope (its attributes, then its module's) as a dotted path."""
    module = sys.modules[cls.__module__]

    def resolve(name: str) -> str | None:
        for owner in cls.__mro__:
            if name in vars(owner):
                return f"{owner.__module__}.{owner.__qualname__}.{name}"
        if name not in vars(module):
            return None
        obj = vars(module)[name]
        if inspect.ismodule(obj):
            return obj.__name__
        if hasattr(obj, "__module__") and hasattr(obj, "__qualname__"):
            return f"{obj.__module__}.{obj.__qualname__}"
        return f"{module.__name__}.{name}"

    return resolve


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def _space(space: gym.spaces.Space) -> str:
    if isinstance(space, gym.spaces.Box):
        low, high = np.unique(space.low), np.unique(space.high)
        bounds = [f"{v[0]:g}" if v.size == 1 else "per entry" for v in (low, high)]
        return f"`Box({bounds[0]}, {bounds[1]}, {space.shape}, {space.dtype})`"
    return f"`{space}`"


def env_page(env_id: str) -> str:
    """The Markdown page of the registered ``env_id`` (see the module docstring)."""
    if env_id not in ucpr_gym.ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; registered: {ucpr_gym.ENV_IDS}")
    spec = gym.spec(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # an older version of a task
        env = gym.make(env_id)
    try:
        cls = type(env.unwrapped)
        summary, sections = _sections(inspect.getdoc(cls) or "")
        missing = [s for s in SECTIONS if s not in sections]
        if missing:
            raise ValueError(f"{cls.__qualname__}'s docstring has no section {missing}")
        path = f"{cls.__module__}.{cls.__qualname__}"
        vector = spec.vector_entry_point
        facts = [
            ("id", f"`{env_id}`"),
            ("make", f'`gymnasium.make("{env_id}")`'),
            ("class", f"[`{cls.__qualname__}`][{path}]"),
            (
                "vector env",
                f"[`{vector.rsplit(':', 1)[1]}`][{vector.replace(':', '.')}] "
                f'(`gymnasium.make_vec("{env_id}", num_envs=N)`)'
                if isinstance(vector, str)
                else "none: `gymnasium.make_vec` runs copies of the single env",
            ),
            ("action space", _space(env.action_space)),
            ("observation space", _space(env.observation_space)),
            ("episode", f"{env.spec.max_episode_steps} `step` calls (defaults)"),
            ("render modes", ", ".join(f"`{m}`" for m in cls.metadata["render_modes"])),
            ("render fps", f"{env.metadata['render_fps']:g} (defaults)"),
        ]
        rows = observation_rows(env, sections["Observation Space"])
    finally:
        env.close()
    resolve = _resolver(cls)
    package = cls.__module__.rsplit(".", 1)[0]  # an env class never lives in an __init__
    text = [f"# {env_id}\n", rewrite_roles(summary, package, resolve) + "\n"]
    text.append(_table(facts[0], facts[1:]) + "\n")
    for title in SECTIONS:
        text.append(f"## {title}\n")
        text.append(rewrite_roles(sections[title], package, resolve) + "\n")
        if title == "Observation Space":
            text.append("### Every entry\n")
            text.append(
                "From `env.unwrapped.observation_names` and `observation_slices` of "
                f'`gymnasium.make("{env_id}")` (default arguments); bounds from its '
                "`observation_space`.\n"
            )
            header = ("index", "name", "group", "scale", "low", "high")
            text.append(_table(header, rows) + "\n")
    return "\n".join(text)
