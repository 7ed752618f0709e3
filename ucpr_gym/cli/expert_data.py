"""Join expert-rollouts files of ``ucpr imitate`` into one, optionally re-laid-out.

    python -m ucpr_gym.cli.expert_data OUT.npz IN.npz [IN.npz ...] [--env-kwargs key=value ...]

The inputs, the output and the re-layout:
:func:`ucpr_gym.training.imitation.expert_data.join_files`.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.command import ErrorParser, run_guarded
from ucpr_gym.training.imitation.expert_data import join_files
from ucpr_gym.training.sb3.factory import parse_env_kwargs

__all__ = ["main"]


def main(
    argv: Sequence[str] | None = None,
    prog: str = "python -m ucpr_gym.cli.expert_data",
) -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the joined file (.npz)")
    parser.add_argument("inputs", type=Path, nargs="+", help="expert_rollouts.npz files")
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="the output's env kwargs (bare: the defaults); each input's observations are "
        "re-laid-out for them (observation-only kwargs such as previous_action; default: "
        "the inputs' own, which must agree)",
    )
    args = parser.parse_args(argv)

    def body() -> int:
        target = None if args.env_kwargs is None else parse_env_kwargs(args.env_kwargs)
        joined_by = shlex.join([*prog.split(), *argv])
        data = join_files(args.out, args.inputs, target, joined_by)
        print(
            f"{args.out}: {len(data.returns)} episodes, {len(data.obs)} samples, "
            f"{data.obs.shape[1]} observation entries"
        )
        return 0

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())
