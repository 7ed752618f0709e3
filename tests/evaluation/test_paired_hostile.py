"""Hostile ``episodes.csv`` files given to ``ucpr compare``: one line naming the file and the
line, exit 2, no traceback; labels that would break the markdown table are escaped."""

from __future__ import annotations

import re

import pytest

from tests.cli_checks import exit2
from ucpr_gym.cli import main

HEADER = "policy,run,seed,rms_error_m\n"


@pytest.mark.parametrize(
    ("rows", "match"),
    [
        ("ref,ref,inf,0.1\na,a,inf,0.2\n", r"bad\.csv:2: seed must be an integer, got 'inf'"),
        ("ref,ref,nan,0.1\na,a,nan,0.2\n", r"bad\.csv:2: seed must be an integer, got 'nan'"),
        ("ref,ref,10000.7,0.1\na,a,10000.7,0.2\n", r"bad\.csv:2: seed must be an integer"),
        ("ref,ref,1,0.1\na,a,1\n", r"bad\.csv:3: fewer fields than the header"),
        ("ref,ref,1\n", r"bad\.csv:2: fewer fields than the header"),
        ("ref,ref,1,0.1,9\n", r"bad\.csv:2: more fields than the header"),
        ('ref,ref,1,"' + ("x" * 60000 + "\n") * 3 + '"\n', r"bad\.csv:2: not an episodes\.csv"),
    ],
    ids=[
        "seed_inf",
        "seed_nan",
        "seed_fraction",
        "short_row",
        "short_row_no_metric",
        "long_row",
        "oversized_field",
    ],
)
def test_a_bad_row_is_one_line_naming_the_file_and_line(tmp_path, capsys, rows, match):
    path = tmp_path / "bad.csv"
    path.write_text(HEADER + rows)
    err = exit2(main, ["compare", str(path), "--reference", "ref"], capsys)
    assert re.search(match, err), err


def test_labels_with_a_pipe_or_a_line_break_do_not_break_the_table(tmp_path, capsys):
    path = tmp_path / "episodes.csv"
    path.write_text(HEADER + 'ref,ref,1,0.1\na|b,r|1,1,0.2\n"x\ny","r\n2",1,0.3\n')
    assert main(["compare", str(path), "--reference", "ref"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [line for line in lines if line.startswith("| ") and "episodes |" in line]
    assert len(rows) == 2, lines
    for line in rows:  # 6 cells: 7 unescaped pipes
        assert line.replace("\\|", "").count("|") == 7, line
    assert rows[0].startswith("| a\\|b | r\\|1 |") and rows[1].startswith("| x\\ny | r\\n2 |")
