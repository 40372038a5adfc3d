"""The SIMPLE stop test on synthetic residuals and a monitor-probe file written as the solver would."""

from __future__ import annotations

import math

from roomflow.core.foam import FoamLog
from roomflow.solve.convergence import ConvergenceCriteria, ConvergenceMonitor

SETTLED = {"Ux": 5e-5, "Uy": 5e-5, "Uz": 2e-5, "p": 5e-4, "k": 1e-5, "epsilon": 1e-5}


def _drive(tmp_path, speeds, residuals, window=10):
    """Feed iterations one by one (probe line written, then the next ``Time =`` line parsed);
    returns (monitor, iteration at which it asked to stop or None)."""
    probe = tmp_path / "U"
    probe.write_text("# Probe 0 (0.5 0.4 1.1)\n#       Probe             0\n#        Time\n")
    monitor = ConvergenceMonitor(ConvergenceCriteria(monitor_window=window), probe, ["m1"], cap=len(speeds))
    log = FoamLog()
    for index, (speed, residual) in enumerate(zip(speeds, residuals), start=1):
        with open(probe, "a") as handle:
            handle.write(f"{index} ({speed} 0 0)\n")
        log.residuals.append(dict(residual))
        if monitor(log) is not None:
            return monitor, index, log
    return monitor, None, log


def test_stops_only_when_residuals_and_monitor_speeds_have_settled(tmp_path):
    speeds = [0.2 * (1 - 0.5 ** (i / 3)) + 0.05 for i in range(60)]  # settles to 0.25 m/s
    monitor, stopped, log = _drive(tmp_path, speeds, [SETTLED] * 60)
    assert stopped is not None and 20 < stopped < 60
    window = speeds[stopped - 11: stopped]
    assert (max(window) - min(window)) / window[-1] <= 0.01
    window_before = speeds[stopped - 12: stopped - 1]
    assert (max(window_before) - min(window_before)) / window_before[-1] > 0.01  # it stopped at the first chance
    record = monitor.record(log)
    assert record.converged and record.monitor_change["m1"] <= 0.01


def test_settled_speeds_with_a_high_pressure_residual_run_to_the_cap(tmp_path):
    residuals = [dict(SETTLED, p=2e-3)] * 40
    monitor, stopped, log = _drive(tmp_path, [0.25] * 40, residuals)
    assert stopped is None
    record = monitor.record(log)
    assert not record.converged and "iteration cap 40" in record.reason and "p=0.002>0.001" in record.reason


def test_drifting_monitor_blocks_the_stop_and_is_named(tmp_path):
    speeds = [0.25 + 0.002 * i for i in range(40)]  # 0.8 %/iteration drift
    monitor, stopped, log = _drive(tmp_path, speeds, [SETTLED] * 40)
    assert stopped is None
    record = monitor.record(log)
    assert not record.converged and "monitor m1 |U| changed" in record.reason


UNSETTLED = dict(SETTLED, Ux=3e-3)  # SIMPLE never passes the residual test


def _drive_averaged(tmp_path, speeds, cap, average_window):
    probe = tmp_path / "U"
    probe.write_text("# Probe 0 (0.5 0.4 1.1)\n#       Probe             0\n#        Time\n")
    criteria = ConvergenceCriteria(monitor_window=10, average_window=average_window)
    monitor = ConvergenceMonitor(criteria, probe, ["m1"], cap=cap)
    log = FoamLog()
    for index, speed in enumerate(speeds[:cap], start=1):
        with open(probe, "a") as handle:
            handle.write(f"{index} ({speed} 0.01 0)\n")
        log.residuals.append(dict(UNSETTLED))
        assert monitor(log) is None
    return monitor, log


def test_a_flapping_flow_is_recorded_time_averaged_over_the_window(tmp_path):
    speeds = [0.1 + 0.05 * math.sin(2 * math.pi * i / 37) for i in range(1, 401)]  # swings +-50 % for ever
    monitor, log = _drive_averaged(tmp_path, speeds, cap=400, average_window=150)
    assert monitor.uses_average(log)
    record = monitor.record(log)
    assert not record.converged and record.status == record.verdict == "time-averaged"
    assert record.averaged_iterations == 150 and "iterations 251-400" in record.reason
    assert record.monitor_change["m1"] > 0.5  # the instantaneous test fails by far ...
    assert record.average_monitor_change["m1"] <= 0.1  # ... the window's halves have one mean
    assert record.average_monitor_change_limit == 0.1


def test_a_drifting_average_is_not_converged_and_the_start_up_is_never_averaged(tmp_path):
    speeds = [0.1 + 0.001 * i for i in range(1, 401)]  # the mean keeps moving
    monitor, log = _drive_averaged(tmp_path, speeds, cap=400, average_window=150)
    record = monitor.record(log)
    assert record.status == "not converged" and "has not settled" in record.reason
    assert record.average_monitor_change["m1"] > 0.1
    # a window longer than half the cap would average the start-up: no averaging then
    assert ConvergenceCriteria(average_window=200).average_start(400) == 200
    assert ConvergenceCriteria(average_window=201).average_start(400) is None
    assert ConvergenceCriteria(average_window=0).average_start(400) is None


def test_a_run_that_converges_is_recorded_converged_not_averaged(tmp_path):
    speeds = [0.2 * (1 - 0.5 ** (i / 3)) + 0.05 for i in range(60)]
    monitor, stopped, log = _drive(tmp_path, speeds, [SETTLED] * 60)
    record = monitor.record(log)
    assert record.status == "converged" and record.averaged_iterations == 0 and not monitor.uses_average(log)
