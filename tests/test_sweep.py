"""Sweeps (diagrams/sweep.py, diagrams/run_metrics.py, scripts/sweep.py): metrics by their
definitions, sweep rows against single runs, lanes against single runs, the Dask backend
against the local one, an interrupted sweep resumed, a raising run recorded."""

import csv
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from diagrams.controllers import PROPOSED, RFC, RFC_VELOCITY
from diagrams.experiments import run_experiment
from diagrams.run_metrics import METRICS, SAFETY_METRICS, accumulate, metrics_of_columns
from diagrams.sweep import Design, Sweep, expand, run_lanes, run_sweep, scenario_of
from oracles import scenario

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "sweep.py")
T = 1e-4


def fabricated(n=2001, t_c=0.05, peak=3.0):
    """A run of 0.2 s: free until t_c, a 5 ms impact at ``peak``, then 2 % above a 1 N
    command; y off its command by 1 mm at one sample; x moving at 0.5 m/s."""
    t = np.arange(n) * T
    f = np.where(t < t_c - T / 2, 0.0, np.where(t < t_c + 0.005 - T / 2, peak, 1.02))
    cols = {"t": t, "x": 0.2 + 0.5 * t, "y": np.full(n, 0.23), "f_env_x": f, "f_hat_x": f,
            "f_cmd_x": np.ones(n), "y_cmd": np.full(n, 0.23), "phase": np.zeros(n),
            "d_a": np.zeros(n)}
    cols["y"][100] += 1e-3
    return cols


def test_metrics_by_their_definitions():
    """Each metric of a fabricated run, computed by hand from its definition."""
    c = fabricated()
    m = accumulate(c["t"], c, duration=0.2, t_switch=0.1, period=T)
    assert m["contact_time"] == pytest.approx(0.05, abs=1e-12)
    assert m["contact_velocity"] == pytest.approx(0.5, rel=1e-9)
    assert m["peak_force"] == 3.0
    assert m["final_force_error"] == pytest.approx(0.02, rel=1e-9)   # 1.02 - 1 on [0.1, 0.2]
    assert m["y_max_dev"] == pytest.approx(1e-3, rel=1e-9)
    assert m["overshoot"] == pytest.approx(0.02, rel=1e-9)           # after t_switch = 0.1
    # outside the 5 % band only during the impact: settled at its end, 5 ms after contact
    assert m["settling_time"] == pytest.approx(0.005, abs=T / 2)
    assert m["diverged"] == 0
    none = accumulate(c["t"], dict(c, f_env_x=np.zeros_like(c["t"])), 0.2, 0.1, T)
    assert math.isnan(none["contact_time"]) and math.isnan(none["settling_time"])
    short = accumulate(c["t"], c, duration=0.2, t_switch=0.5, period=T)
    assert math.isnan(short["overshoot"])                            # ends before t_switch


@pytest.mark.parametrize("t_switch", [1.0, 0.25])
def test_online_metrics_equal_the_metrics_of_the_logged_run(t_switch):
    """RunMetrics (online, in the diagram) and metrics_of_columns (the CSV's columns) agree
    exactly on the same run; with the switch inside the run every safety metric is
    measured (the constrained phase's quasi-static force included)."""
    s = scenario(RFC, "exp1", 0.3, **{"phase.t_switch": t_switch})
    online = run_lanes([s])[0]
    offline = metrics_of_columns(run_experiment(s).columns, s)
    for k in METRICS:
        a, b = online[k], offline[k]
        assert (math.isnan(a) and math.isnan(b)) or a == b, k
    finite = [k for k in SAFETY_METRICS if math.isfinite(online[k])]
    assert finite == [k for k in SAFETY_METRICS if t_switch < 0.3 or k != "quasi_static_force"]


def test_lanes_equal_single_runs():
    """One diagram with N lanes of random scenarios (gains, surfaces, switch times per lane)
    gives each lane the metrics of its own single run, to 1e-9 relative."""
    rng = np.random.default_rng(3)
    S = [scenario(RFC_VELOCITY, "exp1", 0.25, **{
        "surface.stiffness": float(rng.choice([2e4, 4e4, 1e5])),
        "surface.damping": float(rng.uniform(5, 50)),
        "control.K_v": float(rng.uniform(5, 30)), "control.K_f": float(rng.uniform(2, 5)),
        "surface.gap": float(rng.uniform(0.01, 0.02))}) for _ in range(4)]
    laned = run_lanes(S)
    for s, m in zip(S, laned):
        single = run_lanes([s])[0]
        for k in METRICS:
            a, b = m[k], single[k]
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9), k


def _sweep(grid):
    base = scenario(RFC, "exp1", 0.15, **{"surface.gap": 0.01})   # contact within the run
    design = Design(tuple(grid))
    return Sweep(base, design, expand(design))


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_sweep_rows_equal_single_runs_and_grid_order(tmp_path):
    """The grid is the cartesian product in order; every row equals its single run's metrics
    (through the CSV's repr of floats: exactly)."""
    sw = _sweep([("control.K_f", (2.86, 5.0)), ("controller", (RFC, PROPOSED))])
    res = run_sweep(sw, tmp_path, workers=2, progress=False)
    assert res["missing"] == []
    rows = _rows(tmp_path / "results.csv")
    assert [(r["control.K_f"], r["controller"]) for r in rows] == \
        [("2.86", RFC), ("2.86", PROPOSED), ("5.0", RFC), ("5.0", PROPOSED)]
    for r in rows:
        s = scenario_of(sw.base, {"control.K_f": float(r["control.K_f"]),
                                  "controller": r["controller"]})
        m = metrics_of_columns(run_experiment(s).columns, s)
        for k in METRICS:
            got = float(r[k])
            assert (math.isnan(got) and math.isnan(m[k])) or got == m[k], k


def test_a_run_that_raises_is_recorded_and_the_others_go_on(tmp_path):
    """A surface too stiff for the plant's step is refused when its diagram is built: that
    run's row carries the error (naming the stiffness), the other runs are measured."""
    sw = _sweep([("surface.stiffness", (4e4, 1e13))])
    run_sweep(sw, tmp_path, workers=1, progress=False)
    rows = _rows(tmp_path / "results.csv")
    assert rows[0]["error"] == "" and float(rows[0]["peak_force"]) > 0
    assert "stiffness" in rows[1]["error"] and math.isnan(float(rows[1]["peak_force"]))


def test_dask_backend_equals_local(tmp_path):
    pytest.importorskip("distributed")
    sw = _sweep([("control.K_f", (2.86, 4.0, 5.0))])
    run_sweep(sw, tmp_path / "local", workers=2, progress=False)
    run_sweep(sw, tmp_path / "dask", workers=2, backend="dask", progress=False)
    assert _rows(tmp_path / "local" / "results.csv") == _rows(tmp_path / "dask" / "results.csv")


def test_killed_sweep_resumes_to_the_same_results(tmp_path):
    """Kill a sweep part-way (SIGKILL of the whole process group): the finished rows stay,
    the script says how many remain on resume, and --resume gives the results.csv of an
    uninterrupted sweep."""
    args = ["--controller", RFC, "--duration", "0.3", "--grid", "control.K_f=2,3,4,5,6,7,8,9",
            "--workers", "1"]
    full = tmp_path / "full"
    r = subprocess.run([sys.executable, SCRIPT, *args, "--out", str(full)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    part = tmp_path / "part"
    p = subprocess.Popen([sys.executable, SCRIPT, *args, "--out", str(part)], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline:
        if (part / "results.csv").exists() and len(_rows(part / "results.csv")) >= 2:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    kept = _rows(part / "results.csv")
    assert 2 <= len(kept) < 8
    r = subprocess.run([sys.executable, SCRIPT, "--resume", str(part)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (part / "results.csv").read_text() == (full / "results.csv").read_text()


@pytest.mark.parametrize("args, word", [
    (["--grid", "control.DD=1,2"], "control.DD"),
    (["--grid", "control.D_a[0]=-1,1"], "control.D_a[0]"),
    (["--uniform", "control.K_f=3:1", "--samples", "2"], "--uniform"),
    (["--samples", "3"], "--uniform"),
    (["--grid", "controller=pid"], "controller"),
    (["--workers", "0"], "--workers"),
])
def test_bad_sweep_specifications_are_refused_up_front(tmp_path, args, word):
    r = subprocess.run([sys.executable, SCRIPT, "--out", str(tmp_path / "o"), *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and word in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "results.csv").exists()


def test_laned_experiments_log_each_lane_as_its_single_run():
    """run_experiment_lanes: each lane's logged columns, motion and force equal its single
    run's to 1e-9 relative (the lanes' arithmetic is the same, element-wise)."""
    from diagrams.experiments import run_experiment_lanes
    S = [scenario(PROPOSED, "exp1", 0.25, **{"surface.stiffness": k, "control.D_a[0]": d})
         for k, d in ((2e4, 0.9), (1e5, 3.6), (4e4, 0.0))]
    for s, r in zip(S, run_experiment_lanes(S)):
        single = run_experiment(s)
        for c, v in single.columns.items():
            np.testing.assert_allclose(r.columns[c], v, rtol=1e-9, atol=1e-12, err_msg=c)
        np.testing.assert_allclose(r.q, single.q, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(r.f_env, single.f_env, rtol=1e-9, atol=1e-9)


def test_text_reading_lanes_equal_single_runs():
    """The text reading's acceleration admittance carries lanes too: a laned proposed_text
    diagram gives each lane the metrics of its single run, to 1e-9 relative."""
    from diagrams.controllers import PROPOSED_TEXT
    S = [scenario(PROPOSED_TEXT, "exp1", 0.25, **{"control.D_a[0]": d, "surface.gap": 0.02})
         for d in (0.0, 0.9, 3.6)]
    for s, m in zip(S, run_lanes(S)):
        single = run_lanes([s])[0]
        assert m["error"] == ""
        for k in METRICS:
            a, b = m[k], single[k]
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9), k


def test_batches_run_on_the_sweep_engine_and_return_a_diverging_run_as_its_error():
    """run_scenarios (the claims' batches) on the sweep's engine: one worker, four runs of
    one structure make two chunks of two lanes. Results come back in the order asked, one
    progress call per run, each run as its single run (to 1e-9 relative). A lane that
    diverges (K_f = 1e4: (11)'s loop gain sends tau_m past 1e12 within a millisecond) makes
    its chunk run one scenario at a time, and that run comes back as its DivergenceError."""
    from diagrams.sweep import run_scenarios
    from systems.validation import DivergenceError
    S = [scenario(RFC, "exp1", 0.05, **kw) for kw in (
        {}, {"control.K_f": 1e4}, {"surface.gap": 0.001, "surface.stiffness": 1e5},
        {"surface.gap": 0.001})]
    seen = []
    results = run_scenarios(S, progress=lambda done, total, s, r: seen.append((done, total)),
                            workers=1)
    assert sorted(seen) == [(i, 4) for i in range(1, 5)]
    assert isinstance(results[1], DivergenceError) and results[1].signal == "tau_m"
    assert results[1].time < 1e-3
    for i in (0, 2, 3):
        single = run_experiment(S[i])
        assert results[i].scenario == S[i]
        for c, v in single.columns.items():
            np.testing.assert_allclose(results[i].columns[c], v, rtol=1e-9, atol=1e-12,
                                       err_msg=c)


def test_chunks_deal_the_runs_by_the_plants_substep_count():
    """A group of one structure cut into k chunks: every run in exactly one chunk, none over
    the chunk size, and each chunk holding the same mix of the plant's substep counts (to
    one run per count), the count being the one the built plant takes for each lane."""
    from diagrams.fig6 import build_fig6
    from diagrams.plants import PLANT, plant_substeps
    from diagrams.sweep import chunks
    damping = (5.0, 30.0, 50.0)
    S = [scenario(RFC, "exp1", 0.05, **{"surface.damping": damping[i // 8],   # in order
                                        "surface.stiffness": 1e4 * (1 + i % 4)})
         for i in range(24)]
    robot = build_fig6(S[6:12]).GetSubsystemByName("robot")
    counts = [plant_substeps(s) for s in S]
    assert list(robot.GetSubsystemByName(PLANT).substeps) == counts[6:12]
    assert len(set(counts)) == 3                    # the damping sets 1, 2 and 3 substeps
    out = chunks(S, list(range(24)), workers=2)     # a share of 12 runs: 4 chunks of 6
    assert sorted(i for c in out for i in c) == list(range(24))
    assert len(out) == 4 and all(len(c) == 6 for c in out)
    for n in set(counts):
        per_chunk = [sum(counts[i] == n for i in c) for c in out]
        assert max(per_chunk) - min(per_chunk) <= 1, (n, per_chunk)
