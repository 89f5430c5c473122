"""The suite on Ray: a local Ray that retries a lost worker and redoes only a killed run, and a two-node cluster."""

import importlib.util
import json
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from benchmarks import suite
from benchmarks.suite.results import zoo_folder

pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="the suite runs on Ray: pip install .[bench]")

ROOT = Path(__file__).parent.parent
SMOKE = suite.plan(suite.SUITES["smoke"])
# The Ray variables of the caller's environment would decide for the clusters here
RAY_VARIABLES = ("RAY_ADDRESS", "RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER")
ENVIRON = {
    **{key: value for key, value in os.environ.items() if key not in RAY_VARIABLES},
    "OMP_NUM_THREADS": "1",
    "MPLBACKEND": "Agg",
    "RAY_USAGE_STATS_ENABLED": "0",
}


# Ray runs its workers, and so the suite's training processes, at a low CPU priority: beside the other tests' workers
# on a busy machine they start slowly
SUITE_TIMEOUT = 600


def suite_command(output: Path, *args: str) -> list[str]:
    return [sys.executable, "-m", "benchmarks.suite", "--suite", "smoke", "--output", str(output), *args]


def train_pid(run: suite.Run, output: Path) -> int | None:
    """The pid of the run's ``benchmarks.train`` subprocess, found by its log folder on its command line."""
    folder = str(run.folder(output)).encode()
    for proc in Path("/proc").iterdir():
        try:
            argv = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:  # not a process, or one that just ended
            continue
        if b"benchmarks.train" in argv and folder in argv:
            return int(proc.name)
    return None


def evaluations(run: suite.Run, output: Path) -> dict[str, np.ndarray]:
    """The numbers of a run that do not depend on the clock: its evaluations and its training episodes."""
    folder = zoo_folder(run, output)
    assert folder is not None
    with np.load(folder / "evaluations.npz") as data:
        numbers = {key: data[key] for key in data.files}
    monitor = np.loadtxt(folder / "0.monitor.csv", delimiter=",", skiprows=2, usecols=(0, 1), ndmin=2)
    return {**numbers, "training_episodes": monitor}  # (reward, length) per training episode


def parent_pid(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/cmdline").is_file(), reason="finds the runs' subprocesses in /proc")
def test_killed_run_is_redone_alone_and_a_lost_worker_is_retried(tmp_path):
    # Both start at once: the first two of four runs on two CPUs
    victim, lost, *others = SMOKE
    process = subprocess.Popen(
        suite_command(tmp_path, "--jobs", "2", "--progress-interval", "1"),
        cwd=ROOT,
        env=ENVIRON,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        # Once each has made its log folder, mid-way through its run: kill the victim's training, and the Ray
        # worker that runs the other one (which takes its training with it)
        pids: dict[str, int | None] = {}
        killed: dict[str, int] = {}
        deadline = time.monotonic() + SUITE_TIMEOUT / 2
        while len(killed) < 2 and time.monotonic() < deadline:
            for run in (victim, lost):
                if run.name not in killed:
                    pids[run.name] = pids.get(run.name) or train_pid(run, tmp_path)
                    if (pid := pids[run.name]) is not None and zoo_folder(run, tmp_path) is not None:
                        killed[run.name] = pid if run is victim else parent_pid(pid)
                        os.kill(killed[run.name], signal.SIGKILL)
            time.sleep(0.05)
        assert len(killed) == 2, f"the runs did not start: {pids}"
        first, _ = process.communicate(timeout=SUITE_TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 1, first
    assert "0/4 runs already done, 4 to run" in first and "CPUs on 1 node(s)" in first
    assert f"FAILED   {victim.name} (exit code -9)" in first
    assert not suite.is_done(victim, tmp_path)
    # Ray ran the lost task again, in another worker
    assert f"finished {lost.name}" in first
    assert json.loads((lost.folder(tmp_path) / "result.json").read_text())["worker_pid"] != killed[lost.name]
    assert all(suite.is_done(run, tmp_path) for run in (lost, *others))
    mtimes = {run.name: (run.folder(tmp_path) / "train.log").stat().st_mtime_ns for run in (lost, *others)}

    rerun = subprocess.run(
        suite_command(tmp_path, "--jobs", "2"), cwd=ROOT, env=ENVIRON, capture_output=True, text=True, timeout=SUITE_TIMEOUT
    )
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert "3/4 runs already done, 1 to run" in rerun.stdout
    assert [line.split(" in ")[0] for line in rerun.stdout.splitlines() if line.startswith("finished ")] == [
        f"finished {victim.name}"
    ]
    assert suite.is_done(victim, tmp_path)
    assert {run.name: (run.folder(tmp_path) / "train.log").stat().st_mtime_ns for run in (lost, *others)} == mtimes


# Runs as PID 1 of a private network and PID namespace: loopback is its only address, and whatever it starts ends
# with it. `ray stop` there stops this cluster only.
CLUSTER_SCRIPT = """
set -euo pipefail
ip link set lo up
ray() { "$PYTHON" -c 'from ray.scripts.scripts import main; main()' "$@"; }
trap 'ray stop > "$LOGS/stop.log" 2>&1 || true' EXIT
ray start --head --node-ip-address=127.0.0.1 --port=6379 --num-cpus=1 --include-dashboard=false \\
    --disable-usage-stats --temp-dir="$RAY_TEMP" > "$LOGS/head.log" 2>&1
ray start --address=127.0.0.1:6379 --num-cpus=1 > "$LOGS/worker.log" 2>&1
# The cluster turns away a driver without its token
if RAY_AUTH_TOKEN_PATH="$LOGS/wrong_token" "$PYTHON" -c 'import ray; ray.init(address="127.0.0.1:6379")' \\
    > "$LOGS/wrong_token.log" 2>&1; then
    exit 3
fi
"$PYTHON" -m benchmarks.suite --suite smoke --address 127.0.0.1:6379 --output "$OUTPUT" --progress-interval 1 \\
    > "$LOGS/suite.log" 2>&1
"""


def _can_unshare() -> str | None:
    """Why a private network and PID namespace cannot be made here, or None."""
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        return "needs root on Linux, for unshare -n -p"
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "needs unshare (util-linux) and ip (iproute2)"
    probe = subprocess.run(["unshare", "-n", "-p", "-m", "--fork", "--mount-proc", "true"], capture_output=True)
    return None if probe.returncode == 0 else f"unshare -n -p fails here: {probe.stderr.decode().strip()}"


@pytest.mark.slow
def test_two_node_cluster_matches_a_local_run(tmp_path):
    if (reason := _can_unshare()) is not None:
        pytest.skip(reason)
    local = tmp_path / "local"
    reference = subprocess.run(
        suite_command(local, "--jobs", "2"), cwd=ROOT, env=ENVIRON, capture_output=True, text=True, timeout=SUITE_TIMEOUT
    )
    assert reference.returncode == 0, reference.stdout + reference.stderr

    logs = tmp_path / "logs"
    logs.mkdir()
    # A fresh token for this cluster, its driver and no one else
    (logs / "token").write_text(secrets.token_hex(32))
    (logs / "wrong_token").write_text(secrets.token_hex(32))
    (tmp_path / "cluster.sh").write_text(CLUSTER_SCRIPT)
    # Short: Ray's Unix sockets live under it
    ray_temp = tempfile.mkdtemp(prefix="ray-")
    cluster = tmp_path / "cluster"
    environ = {
        **ENVIRON,
        "PYTHON": sys.executable,
        "LOGS": str(logs),
        "OUTPUT": str(cluster),
        "RAY_TEMP": ray_temp,
        "RAY_AUTH_MODE": "token",
        "RAY_AUTH_TOKEN_PATH": str(logs / "token"),
    }
    try:
        namespace = subprocess.run(
            ["unshare", "-n", "-p", "-m", "--fork", "--mount-proc", "bash", str(tmp_path / "cluster.sh")],
            cwd=ROOT,
            env=environ,
            capture_output=True,
            text=True,
            timeout=SUITE_TIMEOUT,
        )
    finally:
        shutil.rmtree(ray_temp, ignore_errors=True)
    output = "\n".join(f"{path.name}:\n{path.read_text()}" for path in sorted(logs.glob("*.log")))
    assert namespace.returncode == 0, namespace.stdout + namespace.stderr + output
    assert "AuthenticationError" in (logs / "wrong_token.log").read_text()
    assert "2 CPUs on 2 node(s)" in (logs / "suite.log").read_text()

    nodes = set()
    for run in SMOKE:
        assert suite.is_done(run, cluster)
        nodes.add(json.loads((run.folder(cluster) / "result.json").read_text())["node_id"])
        expected, actual = evaluations(run, local), evaluations(run, cluster)
        assert expected.keys() == actual.keys()
        for key in expected:
            np.testing.assert_array_equal(actual[key], expected[key], err_msg=f"{run.name}: {key}")
    assert len(nodes) == 2, "both nodes ran tasks"
