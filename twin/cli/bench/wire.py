"""``emdb bench --wire``: the Zenoh link's costs against the in-process twin, with ``emdb serve`` in another process.

Measures (loopback, lockstep): the round trip of a minimal query (``ZenohDriver.ping``: an unknown goal's
``get_result``) and of a state refresh (``advance(0)``: the server publishes every state topic), the wall time of
one short trajectory served and in process (the per-command overhead), the real-time factor of a long trajectory
both ways, and the wall and CPU time per iteration of a short baseline run both ways (the per-iteration overhead).
On a shared machine wall times mostly measure the load (two processes get more of the CPU than one); CPU seconds
(client plus server) measure the cost. """

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from skills.driver import JointTrajectory, RobotDriver, TrajectoryPoint
from skills.zenoh_driver import ZenohDriver, ZenohDriverConfig

ARM = ("arm_left_1_joint", "arm_left_2_joint", "arm_left_4_joint")


def _stats_ms(samples: list[float]) -> dict[str, float]:
    values = np.array(samples) * 1000.0
    return {"median": float(np.median(values)), "p95": float(np.percentile(values, 95)), "n": float(values.size)}


def _timed(call: Callable[[], object], repeats: int) -> list[float]:
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        samples.append(time.perf_counter() - start)
    return samples


def _start_server(log: Path) -> tuple[subprocess.Popen[bytes], str]:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{probe.getsockname()[1]}"
    process = subprocess.Popen([sys.executable, "-m", "twin.cli", "serve", "--listen", endpoint],
                               stdout=log.open("w"), stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60
    while "listening on" not in log.read_text():
        if time.monotonic() > deadline or process.poll() is not None:
            raise RuntimeError(f"emdb serve did not start: {log.read_text()}")
        time.sleep(0.1)
    return process, endpoint


def _move(driver: RobotDriver, delta: float, duration_s: float, points: int) -> JointTrajectory:
    start = driver.joint_state(ARM).positions
    return JointTrajectory(ARM, tuple(TrajectoryPoint(duration_s * k / points, start + delta * k / points)
                                      for k in range(1, points + 1)), np.full(len(ARM), 0.02))


def _trajectory_costs(driver: RobotDriver, repeats: int) -> dict[str, Any]:
    short = []
    for k in range(repeats):
        trajectory = _move(driver, 0.01 if k % 2 == 0 else -0.01, 1.0 / 60.0, 1)
        start = time.perf_counter()
        driver.execute(trajectory)
        short.append(time.perf_counter() - start)
    rtf = []
    for k in range(3):
        trajectory = _move(driver, -0.2 if k % 2 == 0 else 0.2, 2.0, 100)
        sim_start, wall_start = driver.time_s(), time.perf_counter()
        driver.execute(trajectory)
        rtf.append((driver.time_s() - sim_start) / (time.perf_counter() - wall_start))
    return {"short_trajectory_ms": _stats_ms(short), "real_time_factor_2s_move": float(np.median(rtf))}


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (Linux ``/proc``)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / float(os.sysconf("SC_CLK_TCK"))


def _run_per_iteration(args: list[str], out: Path, server_pid: int | None) -> dict[str, float]:
    """Wall and CPU seconds (this process plus the server's) per iteration of a run."""
    from twin.cli.main import main

    server_before = _cpu_s(server_pid) if server_pid is not None else 0.0
    cpu, start = time.process_time(), time.perf_counter()
    main([*args, "--out", str(out), "--no-progress"])
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    server = _cpu_s(server_pid) - server_before if server_pid is not None else 0.0
    iterations = max(1, len((out / "iterations.csv").read_text().splitlines()) - 1)
    return {"wall_s": wall / iterations, "cpu_s": (cpu + server) / iterations, "iterations": float(iterations)}


def bench_wire(repeats: int = 200, run_trials: int = 2) -> dict[str, Any]:
    """Runs the wire benchmarks (module docstring) and returns their results (times in ms unless named)."""
    from twin.sim.embodied import EmbodiedWorld

    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as folder:
        process, endpoint = _start_server(Path(folder) / "serve.log")
        try:
            driver = ZenohDriver(ZenohDriverConfig(endpoint=endpoint))
            start = time.perf_counter()
            driver.connect(timeout_s=30.0)
            results["connect_ms"] = (time.perf_counter() - start) * 1000.0
            results["service_round_trip_ms"] = _stats_ms([driver.ping() for _ in range(repeats)])
            results["state_refresh_round_trip_ms"] = _stats_ms(_timed(lambda: driver.advance(0.0), repeats))
            results["served"] = _trajectory_costs(driver, repeats // 4)
            driver.close()
            world = EmbodiedWorld()
            try:
                results["in_process"] = _trajectory_costs(world.driver, repeats // 4)
            finally:
                world.close()
            common = ["run", "--condition", "baseline", "--seed", "0", "--trials", str(run_trials)]
            results["per_iteration"] = {
                "in_process": _run_per_iteration([*common, "--world", "twin"], Path(folder) / "local", None),
                "served": _run_per_iteration([*common, "--robot", f"zenoh:{endpoint}"], Path(folder) / "wire",
                                             process.pid),
            }
        finally:
            process.send_signal(signal.SIGTERM)
            process.wait(timeout=30)
    return results


def wire_summary_lines(results: dict[str, Any]) -> list[str]:
    """Human-readable lines of :func:`bench_wire` results."""
    served, local, per = results["served"], results["in_process"], results["per_iteration"]
    extra = 100 * (per["served"]["cpu_s"] / per["in_process"]["cpu_s"] - 1)
    return [
        f"wire: connect {results['connect_ms']:.0f} ms; service round trip median "
        f"{results['service_round_trip_ms']['median']:.2f} ms (p95 {results['service_round_trip_ms']['p95']:.2f}); "
        f"state refresh median {results['state_refresh_round_trip_ms']['median']:.2f} ms",
        f"wire: one-control-period trajectory median {served['short_trajectory_ms']['median']:.2f} ms served vs "
        f"{local['short_trajectory_ms']['median']:.2f} ms in process",
        f"wire: real-time factor of a 2 s move {served['real_time_factor_2s_move']:.1f} served vs "
        f"{local['real_time_factor_2s_move']:.1f} in process",
        f"wire: per iteration CPU (client + server) {per['served']['cpu_s']:.3f} s served vs "
        f"{per['in_process']['cpu_s']:.3f} s in process ({extra:+.0f} %); "
        f"wall {per['served']['wall_s']:.3f} s vs {per['in_process']['wall_s']:.3f} s",
    ]
