"""`make demo`'s job, run into tmp_path."""

from __future__ import annotations

from agents.demo import main


def test_demo_writes_every_planner_and_report(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--dt", "0.05"]) == 0
    for method in ("unplanned", "quintic", "cycloid", "double_s"):
        assert (tmp_path / f"plan_{method}.csv").stat().st_size > 0
        assert (tmp_path / f"plan_{method}.png").read_bytes()[:4] == b"\x89PNG"
    report = (tmp_path / "report.md").read_text()
    assert "| quintic | x | 20–60 | -200.0 | 9.375 (40.00)" in report  # 15/8 · 0.2 m / 40 s
    assert "| P0 | 0, 0, 300 | 16.273 | 16.273 | 16.273 |" in report
    assert "report:" in capsys.readouterr().out


def test_demo_bad_flag(capsys):
    try:
        main(["--speed", "0"])
    except SystemExit as exc:
        assert exc.code == 2
    assert "--speed" in capsys.readouterr().err
