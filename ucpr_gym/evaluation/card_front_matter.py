"""The Hugging Face front matter of a pretrained agent's ``MODEL_CARD.md``.

A card starts with the YAML header that ``huggingface_sb3`` and rl-zoo3 cards carry, so that a
model hub (or any tool that reads model-index metadata) sees what the agent is and how it
scores::

    ---
    library_name: stable-baselines3
    tags: [UCPR-v0, deep-reinforcement-learning, reinforcement-learning, stable-baselines3]
    model-index:
    - name: PPO-UCPR-v0
      results:
      - task: {type: reinforcement-learning, name: reinforcement-learning}
        dataset: {name: UCPR-v0, type: UCPR-v0}
        metrics:
        - {type: rms_err_mm, name: RMS err [mm], value: 0.1333,
           args: {ci95_low: 0.1238, ci95_high: 0.1436}, verified: false}
    ---

The header is generated from the card's own ``## Metrics`` table
(:func:`~ucpr_gym.evaluation.pretrained.card_metrics`) and the agent's ``config.yml`` (``env``,
``algo``), so the two cannot disagree: ``python -m ucpr_gym.cli.model_card --front-matter
pretrained:<name>`` prints the card with it, and a test checks every shipped card against it.
"""

from __future__ import annotations

import re
from typing import Any

from ucpr_gym.config_io import dump_yaml, parse_yaml

__all__ = ["FENCE", "front_matter", "metric_type", "split_front_matter", "with_front_matter"]

FENCE = "---"
_NOT_WORD = re.compile(r"[^a-z0-9]+")


def metric_type(name: str) -> str:
    """A metric's machine name: ``"RMS err [mm]"`` → ``"rms_err_mm"``."""
    return _NOT_WORD.sub("_", name.lower()).strip("_")


def split_front_matter(card: str) -> tuple[dict[str, Any] | None, str]:
    """(the card's YAML header, or None if it has none; the card's body after it).

    Raises:
        ValueError: a header that is opened and never closed, or that is not a YAML mapping.
    """
    lines = card.splitlines(keepends=True)
    if not lines or lines[0].rstrip("\r\n") != FENCE:
        return None, card
    try:
        end = next(k for k in range(1, len(lines)) if lines[k].rstrip("\r\n") == FENCE)
    except StopIteration:
        raise ValueError("model card: the front matter opened by '---' is never closed") from None
    header = parse_yaml("".join(lines[1:end]), "model card front matter")
    if not isinstance(header, dict):
        raise ValueError("model card: the front matter is not a YAML mapping")
    return header, "".join(lines[end + 1 :]).lstrip("\n")


def front_matter(
    metrics: dict[str, tuple[float, float, float]], env_id: str, algo: str
) -> dict[str, Any]:
    """The header of a card: ``library_name``, ``tags`` and one ``model-index`` result on
    ``env_id`` with every metric of ``metrics`` (name → (value, CI low, CI high))."""
    return {
        "library_name": "stable-baselines3",
        "tags": [
            env_id,
            "deep-reinforcement-learning",
            "reinforcement-learning",
            "stable-baselines3",
            "ucpr_gym",
        ],
        "model-index": [
            {
                "name": f"{algo.upper()}-{env_id}",
                "results": [
                    {
                        "task": {
                            "type": "reinforcement-learning",
                            "name": "reinforcement-learning",
                        },
                        "dataset": {"name": env_id, "type": env_id},
                        "metrics": [
                            {
                                "type": metric_type(name),
                                "name": name,
                                "value": value,
                                "args": {"ci95_low": low, "ci95_high": high},
                                "verified": False,
                            }
                            for name, (value, low, high) in metrics.items()
                        ],
                    }
                ],
            }
        ],
    }


def with_front_matter(card: str, header: dict[str, Any]) -> str:
    """``card`` with ``header`` as its front matter (an existing header is replaced)."""
    _, body = split_front_matter(card)
    text = dump_yaml(header, allow_unicode=True, width=100)
    return f"{FENCE}\n{text}{FENCE}\n\n{body}"
