"""The real-time benchmark's witness of who had the CPU when a 60 Hz cycle was missed."""

from __future__ import annotations

from framework.server.bench import (
    read_cpu_times,
    read_major_faults,
    read_run_queue_wait,
    stall_witness,
)

# The first line of Linux's /proc/stat (proc(5)): user nice system idle iowait irq softirq steal
# guest guest_nice, in USER_HZ (100 per second).
PROC_STAT = "cpu  1041261 4003 90324 927463 2164 0 10241 6763 0 0\ncpu0 1 2 3 4 5 6 7 8 0 0\n"


def test_steal_and_total_are_read_from_the_cpu_line(tmp_path):
    path = tmp_path / "stat"
    path.write_text(PROC_STAT)
    steal, total = read_cpu_times(str(path))
    assert steal == 67.63  # 6763 ticks
    assert abs(total - (1041261 + 4003 + 90324 + 927463 + 2164 + 0 + 10241 + 6763) / 100) < 1e-9


def test_missing_or_foreign_files_give_none(tmp_path):
    assert read_cpu_times(str(tmp_path / "absent")) is None
    (tmp_path / "odd").write_text("intr 1 2 3\n")
    assert read_cpu_times(str(tmp_path / "odd")) is None
    assert read_run_queue_wait(str(tmp_path / "absent")) is None


def test_this_process_has_a_run_queue_wait_on_linux():
    wait = read_run_queue_wait()
    assert wait is None or wait >= 0.0


def test_a_miss_is_charged_the_steal_of_the_seconds_its_stall_overlaps():
    # Samples once a second: steal grows by 10 ms a second, except 60 ms in [2, 3] s; the
    # server's own run-queue wait grows by 1 ms a second.
    samples = [(0.0, 5.00, 0.000), (1.0, 5.01, 0.001), (2.0, 5.02, 0.002),
               (3.0, 5.08, 0.003), (4.0, 5.09, 0.004)]
    witness = stall_witness(samples, [(2.5, 0.040), (3.02, 0.045)])
    assert witness["intervals"] == 4
    assert witness["median_steal_ms"] == 10.0  # of 10, 10, 60, 10
    assert witness["total_steal_s"] == 0.09
    first, second = witness["misses"]
    assert first == {"at_s": 2.5, "late_ms": 40.0, "steal_ms": 60, "wait_ms": 1.0,
                     "major_faults": None}  # three-item samples: no fault counts
    # A stall from 2.975 s to 3.02 s overlaps the seconds [2, 3] and [3, 4].
    assert second["steal_ms"] == 70 and second["wait_ms"] == 2.0


def test_major_faults_are_field_12_of_proc_pid_stat(tmp_path):
    # proc(5): pid (comm) state ppid pgrp session tty_nr tpgid flags minflt cminflt majflt ...;
    # the command name may hold spaces and parentheses.
    path = tmp_path / "stat"
    path.write_text("4242 (kick (off) x) S 1 4242 4242 0 -1 4194560 8123 0 37 0 120 30 0 0 "
                    "20 0 3 0 1000 123456789 9000 18446744073709551615\n")
    assert read_major_faults(str(path)) == 37
    assert read_major_faults(str(tmp_path / "absent")) is None
    (tmp_path / "odd").write_text("no fields here\n")
    assert read_major_faults(str(tmp_path / "odd")) is None
    assert read_major_faults() >= 0  # this process, on Linux


def test_a_miss_is_charged_the_major_faults_of_the_seconds_its_stall_overlaps():
    samples = [(0.0, 5.00, 0.000, 10), (1.0, 5.01, 0.001, 10), (2.0, 5.02, 0.002, 14),
               (3.0, 5.03, 0.003, 14)]
    witness = stall_witness(samples, [(1.5, 0.03), (2.5, 0.02)])
    assert witness["total_major_faults"] == 4
    assert [miss["major_faults"] for miss in witness["misses"]] == [4, 0]
    assert witness["misses"][0]["steal_ms"] == 10
