"""``ucpr simulate --dt``: refused before the simulator starts when it is longer than the plan,
shorter than or not a multiple of the physics step, or would need too many samples; the
streamed CSV equals ``np.savetxt``'s."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from ucpr_gym.cli.simulate import SIM_COLUMNS, _write_csv, check_dt, main
from ucpr_gym.sim import SimParams

PHYSICS_DT = SimParams().physics_dt_s


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--dt", "100"], "--dt 100 is longer than the plan (80 s"),
        (["--dt", "80.001", "--speed", "1"], "longer than the plan"),
        (["--dt", "2", "--speed", "64"], "longer than the plan (1.25 s"),
        (["--dt", str(PHYSICS_DT / 2)], "smaller than the physics step"),
        (["--dt", "1e-9"], "smaller than the physics step"),
        (["--dt", str(PHYSICS_DT * 1.5)], "must be a multiple of the physics step"),
        (["--speed", "1e-6"], "use dt >= "),
    ],
)
def test_bad_dt_is_one_line_before_the_simulator_starts(tmp_path, capsys, argv, message):
    out = tmp_path / "sim.csv"
    t0 = time.process_time()
    code = main(["--method", "quintic", *argv, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert message in err, err
    assert time.process_time() - t0 < 5.0  # no simulation ran
    assert not list(tmp_path.iterdir())


def test_good_dt_values_pass_the_check():
    check_dt(PHYSICS_DT, 80.0)
    check_dt(0.01, 80.0)
    check_dt(80.0, 80.0)  # the start and the end


def test_streamed_sim_csv_equals_savetxt(tmp_path):
    rng = np.random.default_rng(3)
    n = 20_000
    trace = SimpleNamespace(
        t_s=np.arange(n) * 0.01,
        **{
            k: rng.normal(size=(n, 3))
            for k in ("p_m", "p_ref_m", "cable_length_m", "tension_n", "tension_model_n")
        },
    )
    for units, k in (("m", 1.0), ("mm", 1000.0)):
        out, ref = tmp_path / f"{units}.csv", tmp_path / f"{units}_ref.csv"
        _write_csv(out, trace, units)
        data = np.column_stack(
            [
                trace.t_s,
                trace.p_m * k,
                trace.p_ref_m * k,
                trace.cable_length_m * k,
                trace.tension_n,
                trace.tension_model_n,
            ]
        )
        np.savetxt(ref, data, delimiter=",", header=",".join(SIM_COLUMNS), comments="", fmt="%.9g")
        assert out.read_bytes() == ref.read_bytes()
