"""``ucpr simulate``: outputs and bad-input rules (one stderr line, exit 2, no partial output)."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.cli.simulate import SIM_COLUMNS, main


def _read(path):
    header = path.read_text().splitlines()[0]
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "--video" in capsys.readouterr().out


def test_csv_columns_and_plot(tmp_path, capsys):
    out, png = tmp_path / "sim.csv", tmp_path / "sim.png"
    assert (
        main(
            [
                "--method",
                "quintic",
                "--speed",
                "16",
                "--dt",
                "0.01",
                "--out",
                str(out),
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    header, data = _read(out)
    assert header == ",".join(SIM_COLUMNS)
    assert header == "t,x,y,z,x_ref,y_ref,z_ref,l1,l2,l3,T1,T2,T3,Tm1,Tm2,Tm3"
    assert data.shape == (501, 16) and np.all(np.isfinite(data))
    assert np.allclose(np.diff(data[:, 0]), 0.01)
    err = np.linalg.norm(data[:, 1:4] - data[:, 4:7], axis=1)
    assert err.max() < 3e-4  # measured 9.4e-5 m
    assert np.allclose(data[:, 10:13], data[:, 13:16], rtol=0.02)  # measured 0.0058
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "wrote" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.csv", "sim.png"]


def test_units_mm(tmp_path):
    m, mm = tmp_path / "m.csv", tmp_path / "mm.csv"
    for path, units in ((m, "m"), (mm, "mm")):
        assert (
            main(
                [
                    "--method",
                    "cycloid",
                    "--speed",
                    "16",
                    "--dt",
                    "0.05",
                    "--units",
                    units,
                    "--out",
                    str(path),
                ]
            )
            == 0
        )
    a, b = _read(m)[1], _read(mm)[1]
    assert np.allclose(b[:, 1:10], 1000 * a[:, 1:10], rtol=1e-8)
    assert np.allclose(b[:, 10:], a[:, 10:])  # tensions stay in N


def test_video(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    video = tmp_path / "sim.mp4"
    assert (
        main(
            [
                "--method",
                "double_s",
                "--speed",
                "16",
                "--out",
                str(tmp_path / "s.csv"),
                "--video",
                str(video),
            ]
        )
        == 0
    )
    reader = imageio.get_reader(video)
    frame = reader.get_data(0)
    assert frame.shape == (240, 320, 3) and reader.count_frames() >= 100
    reader.close()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--method", "quintic", "--dt", "0.0125"], "multiple of the physics step"),
        (["--method", "quintic", "--speed", "400"], "infeasible cable tension"),
        (["--method", "quintic", "--robot", "nope.yaml"], "no such file"),
    ],
)
def test_bad_input_one_line_exit_2_no_output(tmp_path, capsys, argv, message):
    out, png = tmp_path / "x.csv", tmp_path / "x.png"
    assert main([*argv, "--out", str(out), "--plot", str(png)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and err.startswith("ucpr simulate: error:")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [["--method", "spline"], ["--method", "quintic", "--speed", "-1"], ["--method", "quintic"]],
)
def test_bad_arguments_exit_2(tmp_path, capsys, argv):
    extra = [] if argv == ["--method", "quintic"] else ["--out", str(tmp_path / "x.csv")]
    with pytest.raises(SystemExit) as exc:
        main([*argv, *extra])
    assert exc.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output(tmp_path, capsys):
    assert main(["--method", "quintic", "--out", str(tmp_path / "no" / "x.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_a_plan_the_robot_cannot_follow_is_simulated_with_a_one_line_warning(tmp_path, capsys):
    """The slow-winch case: the plan needs 0.124 m/s of drum, the winch gives 0.05 m/s."""
    import yaml

    from ucpr_gym.config_io import config_path

    raw = yaml.safe_load(config_path("robot/paper.yaml").read_text())
    raw["winch"]["rate_max_m_s"] = 0.05
    rfile = tmp_path / "slow.yaml"
    rfile.write_text(yaml.safe_dump(raw))
    out = tmp_path / "sim.csv"
    argv = ["--method", "quintic", "--speed", "8", "--dt", "0.1", "--robot", str(rfile)]
    assert main([*argv, "--out", str(out)]) == 0
    err = capsys.readouterr().err.strip()
    assert err.startswith("ucpr simulate: warning: ") and "\n" not in err
    assert "winch speed" in err and "--speed 3.2234" in err
    assert out.is_file()
    assert main(["--method", "quintic", "--speed", "8", "--dt", "0.1", "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""  # the paper robot follows it: no warning
