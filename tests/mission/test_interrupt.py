"""Interrupting `slam-uav run`: SIGINT or SIGTERM ends the run after its current step with its
outputs written and the recording closed, the process then ends by that signal; `kill -9`
leaves no file under a final name that is not complete."""

from __future__ import annotations

import glob
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from slam_uav.config import load_config
from slam_uav.io.map_server import read_map
from slam_uav.io.tum import read_tum
from slam_uav.mission.interrupt import INTERRUPTED, StopRequest, stop_on_signals
from slam_uav.mission.outputs import run_team_mission
from slam_uav.mission.termination import Termination

ROOT = Path(__file__).resolve().parents[2]


# -- the parts


def test_the_first_signal_asks_the_second_aborts_and_handlers_come_back():
    before = signal.getsignal(signal.SIGINT)
    with stop_on_signals() as stop:
        assert not stop.requested
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested and stop.signum == signal.SIGTERM and stop.exit_code == 143
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is before


def test_outside_the_main_thread_nothing_is_installed():
    seen = []
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN under nohup or a background job

    def body():
        with stop_on_signals() as stop:
            seen.append((stop.requested, signal.getsignal(signal.SIGINT)))

    worker = threading.Thread(target=body)
    worker.start()
    worker.join()
    assert seen == [(False, before)]


def test_the_termination_rule_ends_an_interrupted_run_at_the_end_of_a_step():
    stop = StopRequest()
    end = Termination(10.0, stop)
    assert end.after_step(1.0) is None
    stop.request(signal.SIGINT)
    assert end.after_step(1.0) == INTERRUPTED
    assert end.after_step(10.0) == "timeout"  # a run at its limit ran its course
    assert Termination(10.0).after_step(1.0) is None


def test_a_team_run_stops_too(tmp_path):
    stop = StopRequest()
    stop.request(signal.SIGTERM)  # before the first step: the run ends after it
    cfg = load_config(None, ["mission.max_time_s=30"])
    outcome = run_team_mission("small", "target", [0, 5], cfg, tmp_path, None, None, stop)
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["reason"] == outcome.results["reason"] == INTERRUPTED
    assert results["sim_time_s"] < 0.1 and results["vehicles"] == 2


# -- the command line, in a process of its own


def _start(out: Path, flying_s: float) -> subprocess.Popen:
    """`slam-uav run` on the small world, in a session of its own (a terminal's Ctrl-C goes
    to the whole process group: the simulator and its ray worker); returns once the mission
    is flying (its recording's temporary file exists), plus ``flying_s`` (wall s)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "slam_uav", "run", "--world", "small", "--nav", "target",
         "--max-time", "60", "--out", str(out), "--quiet"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    t0 = time.monotonic()
    while not glob.glob(str(out / "run.rrd.*.tmp")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < 120, "the mission did not start"
        time.sleep(0.1)
    time.sleep(flying_s)
    return proc


def _children(pid: int) -> list[int]:
    found = []
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            fields = Path(stat).read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(Path(stat).parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def rerun_verify(path: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "rerun"
    return subprocess.run(
        [str(exe) if exe.exists() else "rerun", "rrd", "verify", str(path)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_the_run_with_its_outputs_written(tmp_path, sig):
    out = tmp_path / "out"
    proc = _start(out, flying_s=3.0)  # long enough for a map in the world frame
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # as a terminal's Ctrl-C: every process of the group
    else:
        proc.send_signal(sig)  # as `kill PID` or a supervisor
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == -sig, err  # ended by the signal: the shell says 128 + N
    assert f"interrupted by {sig.name}" in err and "Traceback" not in err
    results = json.loads((out / "results.json").read_text())
    assert results["reason"] == INTERRUPTED and 0.0 < results["sim_time_s"] < 60.0
    assert results["completed"] is False  # stopped by its user, whatever its map covers
    t, _, _ = read_tum(out / "trajectory_gt.tum")
    assert t[-1] == pytest.approx(results["sim_time_s"], abs=0.1)
    if results["slam"]["keyframes"]:  # the estimate and its map so far (3 s: always, unloaded)
        assert len(read_tum(out / "trajectory_est.tum")[0]) == results["slam"]["keyframes"]
        assert read_map(out / "map.yaml")[0].size > 0
    check = rerun_verify(out / "run.rrd")
    assert check.returncode == 0, check.stdout + check.stderr
    assert not list(out.glob("*.tmp"))


def test_kill_9_leaves_no_partial_file_under_a_final_name(tmp_path):
    out = tmp_path / "out"
    proc = _start(out, flying_s=1.5)
    children = _children(proc.pid)
    proc.kill()
    proc.communicate(timeout=60)
    readers = {
        "results.json": lambda p: json.loads(p.read_text()),
        "trajectory_gt.tum": read_tum,
        "trajectory_est.tum": read_tum,
        "map.yaml": read_map,
        "map.pgm": lambda p: read_map(out / "map.yaml"),
        "run.rrd": lambda p: rerun_verify(p).check_returncode(),
    }
    for name, read in readers.items():
        if (out / name).exists():  # absent, or complete
            read(out / name)
    assert set(p.name for p in out.iterdir()) - set(readers) <= {p.name for p in out.glob("*.tmp")}
    # the ray worker reads the end of its pipe and goes
    deadline = time.monotonic() + 20
    while any(_alive(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [c for c in children if _alive(c)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"children of the killed run still alive: {left}"
