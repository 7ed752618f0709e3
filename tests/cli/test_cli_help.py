"""Every option of every command has a help string, and ``--help`` shows its default."""

from __future__ import annotations

import argparse
import re

import pytest

from ucpr_gym.cli import (
    TRAINING_COMMANDS,
    build_parser,
    demo,
    evaluate,
    imitate,
    main,
    oracle_student,
    train,
    tune,
)

#: command -> (parser, argv of ``ucpr`` that prints its help)
PARSERS = {
    "train": (train.build_parser("ucpr train"), ["train", "--help"]),
    "evaluate": (evaluate.build_parser("ucpr evaluate"), ["evaluate", "--help"]),
    "imitate": (imitate.build_parser("ucpr imitate"), ["imitate", "--help"]),
    "demo": (demo.build_parser("ucpr demo"), ["demo", "--help"]),
    "tune": (tune.build_parser("ucpr tune"), ["tune", "--help"]),
    "oracle-student": (
        oracle_student.build_parser("ucpr oracle-student"),
        ["oracle-student", "--help"],
    ),
}
_SUB = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
for _name in ("plan", "simulate", "pretrained", "compare"):
    PARSERS[_name] = (_SUB.choices[_name], [_name, "--help"])


def _has_default(action: argparse.Action) -> bool:
    return action.default not in (None, False, [], argparse.SUPPRESS)


def _blocks(text: str) -> dict[str, str]:
    """The help text of each option, keyed by each of its flags."""
    out, current = {}, None
    for line in text.splitlines():
        m = re.match(r"^  (-[^ ].*?)(?:  +(.*))?$", line)
        if m:
            current = [f.split(" ")[0] for f in m.group(1).split(", ")]
            for flag in current:
                out[flag] = m.group(2) or ""
        elif current and line.startswith("    "):
            for flag in current:
                out[flag] += " " + line.strip()
        else:
            current = None
    return out


def test_every_training_command_is_covered():
    assert set(TRAINING_COMMANDS) <= set(PARSERS)


@pytest.mark.parametrize("name", sorted(PARSERS))
def test_help_shows_every_default(name, capsys):
    parser, argv = PARSERS[name]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    blocks = _blocks(capsys.readouterr().out)
    options = [a for a in parser._actions if a.option_strings and a.dest != "help"]
    assert options
    for action in options:
        text = blocks[action.option_strings[-1]]
        assert action.help and text, f"{name} {action.option_strings}: no help"
        if _has_default(action):
            assert "default" in text, f"{name} {action.option_strings}: {text!r}"


def test_defaults_are_the_real_ones(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--help"])
    assert exc.value.code == 0
    blocks = _blocks(capsys.readouterr().out)
    assert "(default: 20)" in blocks["--episodes"] and "(default: 10000)" in blocks["--seed"]
    for name in ("oracle", "zero", "integral", "cascade", "fixed_masts", "mast_planner"):
        assert name in blocks["--baselines"]
    with pytest.raises(SystemExit) as exc:
        main(["train", "--help"])
    assert exc.value.code == 0
    blocks = _blocks(capsys.readouterr().out)
    assert "(default: 10000)" in blocks["--eval-freq"] and "(default: runs)" in blocks["-f"]
    assert "rounds up to whole rollouts" in blocks["-n"]


def test_evaluate_baseline_names_match_the_baselines():
    import gymnasium as gym

    from ucpr_gym.baselines import scripted_baselines

    for env_id, names in evaluate.BASELINE_NAMES.items():
        env = gym.make(env_id)
        assert tuple(b.name for b in scripted_baselines(env)) == names
        env.close()


def test_demo_description_is_whole_sentences():
    description = demo.build_parser().description
    assert description.endswith(".") and "make demo" not in description.split(".")[0]
