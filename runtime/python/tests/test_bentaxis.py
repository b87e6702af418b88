"""The bentaxis Python package against the runtime it calls: the same runs, tables and
errors as the command line, sweeps local and on a real dask cluster."""

import csv
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import bentaxis

# A short run without friction or the sources' split: two revolutions at 1500 rpm.
QUICK = dict(duration=0.08, rate=5000, friction=False, contributions=False)


def same_runs(a, b):
    """Two runs are the same: every column and line equal, the summary equal but
    for the wall-clock time each run measured."""
    assert a.timeseries.keys() == b.timeseries.keys()
    for k in a.timeseries:
        assert np.array_equal(a.timeseries[k], b.timeseries[k]), k
    for k in a.harmonics:
        assert list(a.harmonics[k]) == list(b.harmonics[k]), k
    sa, sb = dict(a.summary), dict(b.summary)
    sa.pop("wall_time_s")
    sb.pop("wall_time_s")
    assert sa == sb


def test_params_are_the_reference_pump_in_si():
    p = bentaxis.params()
    assert p["N"] == 9
    assert p["R"] == pytest.approx(0.039)
    assert p["Mp"] == pytest.approx(0.070)
    assert "member" not in p


def test_params_read_a_file_with_members_own_values(tmp_path):
    reference = os.path.join(os.path.dirname(__file__), "..", "..", "..", "model-dsl", "models", "reference.toml")
    text = open(reference).read() + '\n[member.3]\nMp = "0.072 kg"\n'
    path = tmp_path / "own.toml"
    path.write_text(text)
    p = bentaxis.params(path)
    assert p["member"] == {3: {"Mp": pytest.approx(0.072)}}


def test_simulate_returns_the_tables_the_command_line_writes(tmp_path):
    out = tmp_path / "run"
    run = bentaxis.simulate(speed_rpm=1500, yoke_deg=30, out=out, plots=False, **QUICK)
    assert isinstance(run.timeseries["time_s"], np.ndarray)
    assert run.summary["samples"] == len(run.timeseries["time_s"]) == 401
    assert run.summary["mean_flow_lpm"] > 100
    # The written CSV holds the same columns and, read back, the same numbers.
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(run.timeseries.keys())
    column = rows[0].index("f_thrust_a3_n")
    written = np.array([float(r[column]) for r in rows[1:]])
    assert np.array_equal(written, run.timeseries["f_thrust_a3_n"])
    assert (out / "manifest.json").exists()
    # In memory the run is the same.
    same_runs(run, bentaxis.simulate(speed_rpm=1500, yoke_deg=30, **QUICK))
    assert run.harmonic("f_thrust_a3_n", 9) > run.harmonic("f_thrust_a3_n", 1)
    frame = run.to_pandas()
    assert len(frame) == 401 and "p_cyl_1_pa" in frame


def test_simulate_takes_expressions_and_says_what_it_chose():
    run = bentaxis.simulate(speed_rpm="1500", yoke_deg="30 - 2*t", friction=False, contributions=False, duration=0.05, rate=4000)
    assert run.chosen == []
    chosen = bentaxis.simulate(speed_rpm=3000, yoke_deg=20, friction=False, contributions=False)
    assert chosen.summary["duration_s"] == pytest.approx(0.12)
    assert any("--duration" in line for line in chosen.chosen)


def test_contributions_split_the_lines_by_source():
    run = bentaxis.simulate(speed_rpm=1500, yoke_deg=30, duration=0.08, rate=5000, friction=False)
    sources = set(run.contributions["source"])
    assert {"pressure", "pistons_and_rods"} <= sources


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(method="euler"), "invalid value 'euler'"),
        (dict(bogus=1), "unexpected argument '--bogus'"),
        (dict(yoke_deg=90), "yoke"),
        (dict(rate=-5), "rate"),
        (dict(params="/no/such/file.toml"), "/no/such/file.toml"),
    ],
)
def test_bad_input_is_a_value_error_with_the_command_lines_message(kwargs, message):
    args = dict(speed_rpm=1500, yoke_deg=30, **QUICK)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        bentaxis.simulate(**args)


def test_kinematics_returns_the_motion_as_arrays():
    k = bentaxis.kinematics(speed_rpm=1500, yoke_deg=30, duration=0.04, rate=1000)
    assert len(k["time"]) == 41
    assert isinstance(k["pistons"]["stroke"], np.ndarray)
    assert k["pistons"]["stroke"].shape == (41, 9)


def test_a_long_run_releases_the_gil():
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    t = threading.Thread(target=tick)
    t.start()
    start = time.monotonic()
    bentaxis.simulate(speed_rpm=1500, yoke_deg=30, duration=1.0, rate=5000, friction=False, contributions=False)
    end = time.monotonic()
    done.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # The other thread ticks through the run at its pace (a tick every 5 ms and
    # its own work), however fast the run: a run that held the GIL would leave it
    # none. The run is long enough for a few dozen ticks on any machine.
    elapsed = end - start
    assert elapsed > 0.05, f"a run of {elapsed:.3f} s is too short to tell"
    assert len(during) >= 0.3 * elapsed / 0.005, f"{len(during)} ticks in {elapsed:.2f} s"


def test_a_local_sweep_is_one_run_per_point_in_the_grids_order():
    runs = bentaxis.sweep(speed_rpm=[1000, 2000], yoke_deg=[10, 30], **QUICK)
    assert [(r.summary["duration_s"]) for r in runs] == [0.08] * 4
    grid = [(1000, 10), (1000, 30), (2000, 10), (2000, 30)]
    for (s, y), r in zip(grid, runs):
        speed = r.timeseries["omega_shaft_rad_s"][0] * 60 / (2 * np.pi)
        assert speed == pytest.approx(s)
        assert r.timeseries["theta_rad"][0] == pytest.approx(np.radians(y))
    same_runs(runs[3], bentaxis.simulate(speed_rpm=2000, yoke_deg=30, **QUICK))


def test_a_failed_point_is_reported_and_the_others_kept():
    with pytest.raises(bentaxis.SweepError) as e:
        bentaxis.sweep(speed_rpm=[1500], yoke_deg=[20, 80], **QUICK)
    assert "1 of 2 operating points failed" in str(e.value)
    assert e.value.runs[0] is not None and e.value.runs[1] is None


def test_a_sweep_on_a_dask_cluster_equals_the_local_sweep():
    distributed = pytest.importorskip("dask.distributed")
    local = bentaxis.sweep(speed_rpm=[1000, 2000], yoke_deg=[10, 30], **QUICK)
    with distributed.LocalCluster(
        n_workers=2, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        remote = bentaxis.sweep(speed_rpm=[1000, 2000], yoke_deg=[10, 30], client=client, **QUICK)
        workers = client.run(os.getpid)
    assert len(set(workers.values())) == 2 and os.getpid() not in workers.values()
    assert len(remote) == len(local)
    for a, b in zip(local, remote):
        same_runs(a, b)


# Python hears Ctrl-C only where SIGINT is not ignored at its start, and a shell ignores
# it for the commands it runs in the background (a CI job started with `&`): the
# scripts below put Python's own handler back, as an interactive session has it.
INTERRUPTIBLE = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "


def test_ctrl_c_stops_a_run_and_leaves_no_directory_that_looks_complete(tmp_path):
    out = tmp_path / "run"
    script = (
        INTERRUPTIBLE + "import bentaxis; "
        f"bentaxis.simulate(speed_rpm=1500, yoke_deg=30, duration=20, rate=5000, out={str(out)!r})"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / ".bentaxis").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err and "interrupted" in err, err
    assert not (out / "manifest.json").exists()
    assert not (out / "summary.json").exists()


def test_ctrl_c_stops_a_local_sweep():
    script = (
        INTERRUPTIBLE + "import bentaxis; "
        "bentaxis.sweep(speed_rpm=[1000, 1500], yoke_deg=[10, 20], duration=20, rate=5000)"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert time.monotonic() - start < 10
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err and "sweep was interrupted" in err, err
