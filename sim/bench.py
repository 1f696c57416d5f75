"""``kickoff bench sim``: how much faster than real time the simulator runs.

Two figures, each the median of several repeats (these machines are noisy):

* physics + control law, 5 vs 5: the :class:`~sim.simulator.Simulator` alone, every robot driven
  by a constant command (radio packets in, no server);
* the whole stack in lockstep: simulator + server core + 10 client processes on loopback that
  answer every ``see`` with a constant ``com`` (:mod:`sim.loadclients`).

The real-time factor is simulated time divided by wall time. With the whole-stack figure comes
the frame's split between the simulator and the rest, and what the socket traffic alone costs
(:func:`transport_floor_ms`). With ``--profile`` it also prints the functions that dominate the
cost of the first figure.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import subprocess
import sys
import time
from typing import TYPE_CHECKING

from framework.world.state import RobotCommand, Team
from framework.world.timing import FRAME_RATE_HZ

if TYPE_CHECKING:
    from sim.simulator import Simulator

# The simulator, the server and the tracker (filterpy, scipy) are imported where they are used:
# building the ``kickoff`` command line must stay cheap, since every robot's client process
# (``kickoff client``) builds it too.

BENCH_COMMAND = RobotCommand(speed_mps=0.8, direction_rad=0.6, omega_radps=1.0)
"""Every robot's constant command: moving and turning, so every equation does real work."""


def _packets(sim: Simulator, sequence: int) -> list[tuple[Team, bytes]]:
    from framework.radio.packet import encode_packet

    return [(team, encode_packet(team, sequence, [BENCH_COMMAND] * sim.n_per_team))
            for team in (Team.BLUE, Team.YELLOW)]


def physics_factor(seconds: float, seed: int, controller: str = "firmware",
                   whole_frame: bool = False) -> float:
    """Real-time factor of physics + control law (radio in) for ``seconds`` of simulated time.

    Args:
        whole_frame: also produce every frame's vision and referee output (the whole simulator).
    """
    from sim.simulator import SimConfig, Simulator

    sim = Simulator(SimConfig(controller=controller), seed=seed)
    frames = round(seconds * FRAME_RATE_HZ)
    packets = [_packets(sim, sequence) for sequence in range(256)]  # encoded outside the clock
    run = sim.step if whole_frame else sim.advance
    started = time.perf_counter()
    for frame in range(frames):
        run(packets[frame & 0xFF])
    return seconds / (time.perf_counter() - started)


def stack_factor(seconds: float, seed: int, controller: str = "firmware"
                 ) -> tuple[float, int, dict]:
    """Real-time factor of simulator + server + 10 client processes in lockstep.

    Returns:
        (factor, late, split): ``late`` counts client answers that missed the server's budget;
        ``split`` is the wall time per frame (ms) of the simulator's frame and of the server's
        step (vision in, ``see`` out, waiting for the ten ``com``, radio out), which run one
        after the other.
    """
    from framework.server.core import ServerConfig, ServerCore
    from framework.server.lockstep import LockstepServer
    from sim.lockstep import LockstepMatch
    from sim.simulator import SimConfig, Simulator

    sim = Simulator(SimConfig(controller=controller), seed=seed)
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    with LockstepServer(core, budget_s=1.0) as server:
        clients = subprocess.Popen(
            [sys.executable, "-m", "sim.loadclients", str(server.port), "10"],
            stdout=subprocess.DEVNULL)
        try:
            if not server.wait_for_clients(10, timeout_s=30.0):
                raise RuntimeError("the 10 load clients did not connect within 30 s")
            match = LockstepMatch(sim, server)
            match.run(30)  # warm-up: the tracker confirms every robot
            frames = round(seconds * FRAME_RATE_HZ)
            late_before = server.stats.late
            in_sim_before = match.simulator_wall_s
            started = time.perf_counter()
            match.run(frames)
            elapsed = time.perf_counter() - started
            in_sim = match.simulator_wall_s - in_sim_before
            split = {"simulator_ms": round(in_sim / frames * 1e3, 3),
                     "server_and_clients_ms": round((elapsed - in_sim) / frames * 1e3, 3)}
            return seconds / elapsed, server.stats.late - late_before, split
        finally:
            clients.terminate()
            clients.wait(timeout=10)


FLOOR_SEE = b"(see " + b"0" * 380 + b")"
"""A stand-in ``see`` for :func:`transport_floor_ms`: as long as a real one (387 bytes)."""


def transport_floor_ms(frames: int = 1200) -> float:
    """Wall time (ms) per frame of the whole stack's socket traffic alone.

    A bare loop, no server: ten ``see``-sized datagrams out to the same load-client process as
    the whole-stack figure (:mod:`sim.loadclients`), and its ten answers back, per frame. What
    the whole stack pays for its 20 datagrams a frame before any simulating, filtering or
    decoding; the median of three runs of ``frames`` frames.
    """
    import selectors
    import socket

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    selector = selectors.DefaultSelector()
    selector.register(sock, selectors.EVENT_READ)
    clients = subprocess.Popen(
        [sys.executable, "-m", "sim.loadclients", str(sock.getsockname()[1]), "10"],
        stdout=subprocess.DEVNULL)
    try:
        addresses: set = set()
        deadline = time.monotonic() + 30.0
        while len(addresses) < 10:  # their init datagrams tell where they are
            if time.monotonic() > deadline:
                raise RuntimeError("the 10 load clients did not start within 30 s")
            selector.select(0.1)
            try:
                addresses.add(sock.recvfrom(65535)[1])
            except BlockingIOError:
                pass

        def frame() -> None:
            for address in addresses:
                sock.sendto(FLOOR_SEE, address)
            answered = 0
            while answered < 10:
                selector.select(1.0)
                while True:
                    try:
                        sock.recvfrom(65535)
                    except BlockingIOError:
                        break
                    answered += 1

        for _ in range(200):
            frame()  # warm-up
        runs = []
        for _ in range(3):
            started = time.perf_counter()
            for _ in range(frames):
                frame()
            runs.append((time.perf_counter() - started) / frames * 1e3)
        return statistics.median(runs)
    finally:
        clients.terminate()
        clients.wait(timeout=10)
        selector.close()
        sock.close()


def profile_top(seconds: float, seed: int, controller: str, rows: int = 12) -> str:
    """The functions that dominate the simulator's own cost (cProfile, by internal time)."""
    profiler = cProfile.Profile()
    profiler.enable()
    physics_factor(seconds, seed, controller)
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(rows)
    return out.getvalue()


def one_core() -> int:
    """Keep this process, and the processes it starts from now on, on one CPU; returns it.

    The targets of ``kickoff bench sim`` are stated for one core, and on one core the figures
    are also steadier: the load clients and the server then hand each frame over without
    waking another CPU.
    """
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def run_sim_bench(args: argparse.Namespace) -> int:
    """Entry point of ``kickoff bench sim``."""
    results: dict = {"seconds": args.seconds, "repeats": args.repeats,
                     "controller": args.controller}
    if args.all_cores:
        results["cpus"] = sorted(os.sched_getaffinity(0))
        print(f"on all the CPUs this process may use: {results['cpus']}")
    else:
        results["cpus"] = [one_core()]
        print(f"on one core (CPU {results['cpus'][0]}), the load clients too")
    print(f"physics + control law, 5 vs 5, {args.seconds:g} s simulated, "
          f"controller {args.controller} ...")
    physics_factor(1.0, 0, args.controller)  # warm-up, not counted: the first run is slower
    physics = [physics_factor(args.seconds, seed, args.controller)
               for seed in range(args.repeats)]
    results["physics_factor_median"] = statistics.median(physics)
    results["physics_factors"] = physics
    print(f"  real-time factor median {statistics.median(physics):.1f}x "
          f"(runs: {', '.join(f'{f:.1f}' for f in physics)}; target 100x)")
    print("the whole simulator (with vision and referee output) ...")
    whole = [physics_factor(args.seconds, seed, args.controller, whole_frame=True)
             for seed in range(args.repeats)]
    results["simulator_factor_median"] = statistics.median(whole)
    results["simulator_factors"] = whole
    print(f"  real-time factor median {statistics.median(whole):.1f}x "
          f"(runs: {', '.join(f'{f:.1f}' for f in whole)})")
    if args.stack:
        print(f"whole stack in lockstep (simulator + server + 10 clients), "
              f"{args.seconds:g} s simulated ...")
        runs = [stack_factor(args.seconds, seed, args.controller)
                for seed in range(args.repeats)]
        stack = [factor for factor, _, _ in runs]
        results["stack_factor_median"] = statistics.median(stack)
        results["stack_factors"] = stack
        results["stack_late_answers"] = sum(late for _, late, _ in runs)
        split = {key: statistics.median(run[2][key] for run in runs) for key in runs[0][2]}
        results["stack_split_ms"] = split
        print(f"  real-time factor median {statistics.median(stack):.1f}x "
              f"(runs: {', '.join(f'{f:.1f}' for f in stack)}; target 30x); "
              f"late answers {results['stack_late_answers']}")
        print(f"  per frame, one after the other: the simulator {split['simulator_ms']:.3f} ms, "
              f"the server and the clients {split['server_and_clients_ms']:.3f} ms")
        floor = transport_floor_ms()
        results["transport_floor_ms"] = floor
        print(f"  of which the 20 datagrams alone (10 sees out, 10 coms back, a bare loop "
              f"and the same load clients) {floor:.3f} ms")
    if args.profile:
        text = profile_top(min(args.seconds, 5.0), 0, args.controller)
        results["profile"] = text
        print(text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=2)
    return 0


def add_bench_parser(targets) -> None:
    """Add ``kickoff bench sim`` to the bench sub-commands."""
    from framework.options import add_logging_options

    bench = targets.add_parser(
        "sim", help="real-time factor of the simulator, alone and with the whole stack")
    bench.add_argument("--seconds", type=float, default=10.0,
                       help="simulated seconds per run (default 10)")
    bench.add_argument("--repeats", type=int, default=5,
                       help="runs per figure; the median is reported (default 5)")
    bench.add_argument("--controller", choices=("numpy", "firmware"), default="firmware",
                       help="the robots' control law: the numpy model or the C firmware")
    bench.add_argument("--no-stack", dest="stack", action="store_false",
                       help="skip the whole-stack figure")
    bench.add_argument("--all-cores", action="store_true",
                       help="let the simulator, the server and the load clients use every CPU "
                            "(default: all on one core, as the targets are stated)")
    bench.add_argument("--profile", action="store_true",
                       help="also print what dominates the simulator's cost")
    bench.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    add_logging_options(bench, default="WARNING")
    bench.set_defaults(run=run_sim_bench)
