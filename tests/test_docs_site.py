"""The documentation site's generators (docsgen/) and its navigation (mkdocs.yml).

The strict build itself (``mkdocs build --strict``: every link, anchor and docstring
cross-reference resolves) is ``make docs``, which CI runs; it needs the ``docs`` extra and
takes longer than a unit test should, so these tests check what the build is made of.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import ucpr_gym
from docsgen.api_pages import api_pages, layers
from docsgen.env_pages import SECTIONS, env_page, env_page_path, observation_rows
from docsgen.roles import rewrite_roles
from docsgen.sweep_pages import PAGE as SWEEPS_PAGE
from docsgen.sweep_pages import sweep_page, sweeps

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _make(env_id: str) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return gym.make(env_id)


def _nav_pages(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, list):
        return [page for item in node for page in _nav_pages(item)]
    return [page for value in node.values() for page in _nav_pages(value)]


@pytest.mark.parametrize("env_id", ucpr_gym.ENV_IDS)
def test_env_page_lists_every_observation_entry_with_its_index(env_id):
    page = env_page(env_id)
    env = _make(env_id)
    try:
        names = env.unwrapped.observation_names
        shape, steps = env.observation_space.shape, env.spec.max_episode_steps
        action_shape = env.action_space.shape
    finally:
        env.close()
    assert len(names) == shape[0]
    for i, name in enumerate(names):
        assert re.search(rf"^\| {i} \| `{re.escape(name)}` \|", page, re.MULTILINE), name
    assert page.startswith(f"# {env_id}\n")
    headings = re.findall(r"^## (.+)$", page, re.MULTILINE)
    assert headings == list(SECTIONS)
    assert f"{shape}, float32)`" in page and f"{action_shape}, float32)`" in page
    assert f"| episode | {steps} `step` calls" in page


def test_env_page_turns_roles_into_cross_references():
    page = env_page("UCPR-v0")
    assert ":func:" not in page and ":class:" not in page and ":meth:" not in page
    # the action scaling's one home, and a method of the env itself
    assert "[`next_correction`][ucpr_gym.envs.tracking.task.next_correction]" in page
    assert (
        "[`action_for_correction`]"
        "[ucpr_gym.envs.tracking.env.UcprTrackingEnv.action_for_correction]" in page
    )


def test_an_observation_group_missing_from_the_docstring_table_is_an_error():
    env = _make("UCPR-v0")
    try:
        section = env.unwrapped.__doc__.split("## Observation Space")[1].split("## Rewards")[0]
        rows = observation_rows(env, section)
        assert [row[3] for row in rows[:3]] == ["/ 5 mm"] * 3  # err: the table's scale
        without = "\n".join(
            line for line in section.splitlines() if not line.strip().startswith("| ``tension``")
        )
        with pytest.raises(ValueError, match="'tension' is not in the docstring's table"):
            observation_rows(env, without)
    finally:
        env.close()


def test_unknown_env_id_is_an_error():
    with pytest.raises(ValueError, match="unknown env id 'UCPR-v9'"):
        env_page("UCPR-v9")


def test_rewrite_roles():
    scope = {"Reference": "ucpr_gym.planning.paths.reference.Reference", "np": "numpy"}
    text = (
        ":func:`~ucpr_gym.laws.cable.tension`, :class:`Reference`, :mod:`.tracking`, "
        ":func:`numpy.clip`, :meth:`np.clip`, :func:`~ucpr_gym.envs.base._helper`, "
        ":data:`UNKNOWN`, :meth:`~Reference.at`, :meth:`Sim.state <ucpr_gym.sim.Sim.state>`"
    )
    assert rewrite_roles(text, "ucpr_gym.baselines", scope.get) == (
        "[`tension`][ucpr_gym.laws.cable.tension], "
        "[`Reference`][ucpr_gym.planning.paths.reference.Reference], "
        "[`tracking`][ucpr_gym.baselines.tracking], "
        "`numpy.clip`, `np.clip`, `_helper`, `UNKNOWN`, "
        "[`at`][ucpr_gym.planning.paths.reference.Reference.at], "
        "[`Sim.state`][ucpr_gym.sim.Sim.state]"
    )
    assert rewrite_roles(":mod:`..laws`", "ucpr_gym.envs", scope.get) == "[`laws`][ucpr_gym.laws]"


def test_api_pages_document_every_module_once_in_layer_order():
    pages = api_pages()
    documented = [module for page in pages for module in page.modules]
    on_disk = sorted(
        ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        for p in (ROOT / "ucpr_gym").rglob("*.py")
    )
    assert sorted(documented) == on_disk
    order = [name for layer in layers() for name in layer]
    tops = [page.package.split(".")[1] for page in pages[1:]]
    assert tops == sorted(tops, key=order.index)
    for page in pages:
        blocks = re.findall(r"^::: (\S+)$", page.markdown(), re.MULTILINE)
        assert blocks == list(page.modules)


def test_the_nav_lists_every_page_once():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = _nav_pages(config["nav"])
    written = [p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")]
    generated = [env_page_path(i) for i in ucpr_gym.ENV_IDS] + [p.path for p in api_pages()]
    generated.append(SWEEPS_PAGE)
    assert len(nav) == len(set(nav))
    assert sorted(nav) == sorted(written + generated)
    assert not set(written) & set(generated)


def test_the_sweeps_page_shows_each_studys_best_trial_from_its_data():
    found = sweeps()
    assert {s.space.name for s in found} == {
        p.name for p in (ROOT / "configs" / "tune" / "leaderboard").glob("*.yaml")
    }
    page = sweep_page(found)
    ran = [s for s in found if s.trials is not None]
    assert ran, "no sweep has data"
    for s in ran:
        values = s.values()
        best = min(values) if s.objective.endswith("_m") else max(values)
        assert float(s.best()["value"]) == best
        assert f"trial {s.best()['number']} of `{s.study}`" in page
    for s in found:
        assert f"`{s.study}`" in page


def test_a_sweep_data_file_without_its_space_is_an_error(tmp_path):
    spaces, data = tmp_path / "spaces", tmp_path / "data"
    spaces.mkdir()
    data.mkdir()
    (data / "nobody.csv").write_text("number,state,value\n")
    with pytest.raises(ValueError, match="nobody.csv name"):
        sweeps(spaces, data)
