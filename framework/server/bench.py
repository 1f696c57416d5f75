"""``kickoff bench server``: what the server costs per frame, and how punctual it is.

1. Core: the server core alone (no sockets) with 10 connected clients. Per frame: two camera
   packets in, merge and Kalman filter, ``see`` to 10 clients, 10 ``com`` in, radio packets out.
   Reports the median and 99th percentile per frame, and the two halves separately. Twice: with
   a regular camera clock (the simulator's, on which the tracker's converged filters take their
   steady-state path, see ``framework/tracking/kalman.py``) and with capture times jittered by
   up to ``JITTER_S`` (a real camera's, on which every frame takes filterpy's full path).
2. Core fuzz (``--core-fuzz N``): N malformed and mutated datagrams through the core's receive
   paths, no sockets; reports the rate and that nothing raised.
3. Real time: the real-time server in this process, and a separate load process sending 60 Hz
   two-camera vision and running 10 version-1 clients that answer every ``see``. Reports missed
   60 Hz cycles, the latency from a vision datagram's arrival to the last ``see`` sent, and what
   the clients received.
4. Flood (``--fuzz N``, off by default): the real-time server in this process with every port
   flooded by N datagrams from another process (framework/server/fuzzload.py) while two more
   processes burn both CPUs and a legitimate client plays blue 1. Reports, per run and the
   median of ``--fuzz-runs`` runs: radio packets a second (60 when the cycle is kept), the
   client's ``see`` a second (60), its sessions lost, radio packets that told its robot
   something it never sent, uncaught exceptions, and the server's memory growth.
"""

from __future__ import annotations

import asyncio
import gc
import json
import logging
import os
import random
import signal
import statistics
import subprocess
import sys
import time

from framework.protocol import messages as msg
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import RealtimeServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from framework.world.timing import FRAME_RATE_HZ


def _percentile(samples: list[float], fraction: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, int(fraction * len(ordered)))]


def _summary_us(samples: list[float]) -> dict:
    return {"median_us": round(statistics.median(samples) * 1e6, 1),
            "p99_us": round(_percentile(samples, 0.99) * 1e6, 1),
            "max_us": round(max(samples) * 1e6, 1)}


def _connected_core() -> tuple[ServerCore, list[tuple]]:
    core = ServerCore(ServerConfig(), start_time=0.0)
    addresses = []
    for team_index, team in enumerate(Team):
        for number in range(1, 6):
            address = ("127.0.0.1", 20000 + 10 * team_index + number)
            core.on_datagram(address, msg.Init(1, number, team, f"bench-{number}").encode(), 0.0)
            addresses.append(address)
    return core, addresses


JITTER_S = 2e-4
"""Largest capture-time jitter (s) of the jittered-clock core measurement."""


def bench_core(frames: int, jitter_s: float = 0.0) -> dict:
    """The core's cost per frame; ``jitter_s`` jitters the capture times (uniform, +-)."""
    core, addresses = _connected_core()
    scene = SyntheticScene(seed=2)
    rng = random.Random(3)
    packets = [scene.packets(k / FRAME_RATE_HZ
                             + (rng.uniform(-jitter_s, jitter_s) if jitter_s else 0.0))
               for k in range(frames)]
    coms = [msg.Com(1000.0 + k % 7, 45.0, 30.0, 0, 0, 0).encode() for k in range(frames)]
    see_part, com_part, whole = [], [], []
    clock = time.perf_counter
    # As RealtimeServer.run does before serving: the heap built at start-up is frozen, so that
    # the garbage collector's full passes do not walk it (see framework/server/realtime.py).
    gc.collect()
    gc.freeze()
    for k in range(frames):
        now = k / FRAME_RATE_HZ
        t0 = clock()
        for packet in packets[k]:
            core.on_vision(packet, now)
        outputs = core.on_frame(now)
        t1 = clock()
        for address in addresses:
            core.on_datagram(address, coms[k], now)
        core.radio_packets(now)
        t2 = clock()
        assert len(outputs) == len(addresses)
        see_part.append(t1 - t0)
        com_part.append(t2 - t1)
        whole.append(t2 - t0)
    gc.unfreeze()
    warm = frames // 10  # the filters start up in the first frames
    return {"frames": frames - warm, "clients": len(addresses), "jitter_s": jitter_s,
            "steady_updates": core.tracker.counters.steady_updates,
            "measurements_used": core.tracker.counters.measurements_used,
            "frame": _summary_us(whole[warm:]),
            "vision_to_see": _summary_us(see_part[warm:]),
            "com_to_radio": _summary_us(com_part[warm:])}


def bench_fuzz(count: int, seed: int = 0) -> dict:
    logging.getLogger("kickoff.server").setLevel(logging.ERROR)  # 100,000 complaints otherwise
    rng = random.Random(seed)
    core, addresses = _connected_core()
    valid = [msg.Init(1, 3, Team.BLUE, "x").encode(), b"(com (1000 90 0 1 15 2))",
             msg.Say(msg.Pass(2, 3.0, (1.0, 2.0), (3.0, 4.0), 1)).encode(), b"(bye)",
             b"(see 1 (RS 1) ((b) 1 2))", SyntheticScene().packets(0.0)[0]]
    started = time.perf_counter()
    for index in range(count):
        base = rng.choice(valid)
        roll = rng.random()
        if roll < 0.3:
            data = rng.randbytes(rng.randrange(80))
        elif roll < 0.7:
            position = rng.randrange(len(base))
            data = base[:position] + bytes([rng.randrange(256)]) + base[position + 1:]
        else:
            data = base[:rng.randrange(len(base) + 1)]
        target = index % 4
        if target == 0:
            core.on_vision(data, index * 1e-4)
        elif target == 1:
            core.on_referee(data, index * 1e-4, legacy=bool(index & 4))
        else:
            core.on_datagram(addresses[index % 10] if target == 2 else ("10.9.9.9", 9), data,
                             index * 1e-4)
    elapsed = time.perf_counter() - started
    rejected = {key: value for key, value in core.counters.items() if "rejected" in key}
    return {"datagrams": count, "seconds": round(elapsed, 2),
            "per_second": round(count / elapsed), "rejected": rejected}


def read_cpu_times(path: str = "/proc/stat") -> tuple[float, float] | None:
    """(steal, total) CPU time of the whole machine in seconds, from Linux's ``/proc/stat``.

    ``steal`` is the time the hypervisor ran something else while this virtual machine's CPUs
    wanted to run (the 8th number of the ``cpu`` line, in USER_HZ = 100 ticks a second). None if
    the file is missing or unreadable (not Linux).
    """
    try:
        with open(path, encoding="ascii") as handle:
            fields = handle.readline().split()
    except OSError:
        return None
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    ticks = [int(value) for value in fields[1:]]
    return ticks[7] / 100.0, sum(ticks[:8]) / 100.0


def read_run_queue_wait(path: str = "/proc/self/schedstat") -> float | None:
    """Seconds this process has spent runnable but waiting for a CPU (``schedstat``'s 2nd
    number)."""
    try:
        with open(path, encoding="ascii") as handle:
            return int(handle.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return None


def proc_stat_fields(path: str = "/proc/self/stat") -> list[str] | None:
    """The fields of a ``/proc/PID/stat`` file from field 3 (the state) on; None if the file is
    missing or unreadable (the process has ended, say).

    Field 2, the command name in parentheses, may itself hold spaces or parentheses, so the
    fields start after the last ``)``.
    """
    try:
        with open(path, encoding="ascii", errors="replace") as handle:
            text = handle.read()
    except OSError:
        return None
    end = text.rfind(")")
    return text[end + 1:].split() if end >= 0 else None


def read_major_faults(path: str = "/proc/self/stat") -> int | None:
    """Major page faults of this process so far (``majflt``, field 12 of ``/proc/PID/stat``).

    A major fault is a page the process touched that was not in memory (its code or data had
    been paged out, and had to be read back from disk): the process sleeps meanwhile, which is
    neither steal time nor waiting for a CPU. None if the file is missing or unreadable.
    """
    fields = proc_stat_fields(path)
    try:
        return int(fields[9]) if fields is not None else None
    except (IndexError, ValueError):
        return None


def stall_witness(samples: list[tuple], missed_at: list[tuple[float, float]]) -> dict:
    """Who had the CPU when a cycle was missed: the hypervisor (steal), other processes, or
    the disk (major page faults).

    Args:
        samples: (clock time, machine steal s, this process's run-queue wait s, this
            process's major page faults), about once a second, in time order; the fourth item
            may be left out.
        missed_at: (clock time, lateness s) of each missed cycle.

    Returns:
        For each missed cycle, the machine's steal time, the server's own run-queue wait and
        its major page faults over the sampling intervals its stall overlaps; and the medians
        per interval over the whole run, to compare with.
    """
    def delta(a, b):
        return None if a is None or b is None else b - a

    samples = [tuple(sample) + (None,) * (4 - len(sample)) for sample in samples]
    intervals = [(t0, t1, delta(s0, s1), delta(w0, w1), delta(f0, f1))
                 for (t0, s0, w0, f0), (t1, s1, w1, f1) in zip(samples, samples[1:])]
    misses = []
    for when, lateness in missed_at:
        overlapping = [(s, w, f) for t0, t1, s, w, f in intervals
                       if t0 <= when and when - lateness <= t1]
        steal = [s for s, _, _ in overlapping if s is not None]
        wait = [w for _, w, _ in overlapping if w is not None]
        faults = [f for _, _, f in overlapping if f is not None]
        misses.append({"at_s": round(when - samples[0][0], 3) if samples else None,
                       "late_ms": round(lateness * 1e3, 1),
                       "steal_ms": round(sum(steal) * 1e3) if steal else None,
                       "wait_ms": round(sum(wait) * 1e3, 1) if wait else None,
                       "major_faults": sum(faults) if faults else None})
    steals = [i[2] for i in intervals if i[2] is not None]
    waits = [i[3] for i in intervals if i[3] is not None]
    faults = [i[4] for i in intervals if i[4] is not None]
    return {"intervals": len(intervals),
            "median_steal_ms": round(statistics.median(steals) * 1e3, 1) if steals else None,
            "median_wait_ms": round(statistics.median(waits) * 1e3, 2) if waits else None,
            "total_steal_s": round(sum(steals), 2) if steals else None,
            "total_major_faults": sum(faults) if faults else None,
            "misses": misses}


def _cpu_sample(clock) -> tuple:
    steal = read_cpu_times()
    return (clock(), None if steal is None else steal[0], read_run_queue_wait(),
            read_major_faults())


async def _sample_cpu(samples: list, clock, period_s: float = 1.0) -> None:
    while True:
        samples.append(_cpu_sample(clock))
        await asyncio.sleep(period_s)


async def _realtime(duration_s: float, clients: int, nice: int = 0,
                    lock_memory: bool = False, rt_priority: int | None = None) -> dict:
    core = ServerCore(ServerConfig(), start_time=time.monotonic())
    server = RealtimeServer(core, ("127.0.0.1", 0), vision=parse_udp_url("udp://127.0.0.1:0"))
    assert server.vision_sock is not None  # a vision URL was given
    vision_port = server.vision_sock.getsockname()[1]
    load = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "framework.server.loadgen", "--server-port",
        str(server.client_port), "--vision-port", str(vision_port), "--clients", str(clients),
        "--duration", str(duration_s), stdout=subprocess.PIPE)
    # Only this process (the server), after the load was started: the load stays an ordinary
    # process at the niceness it was started with.
    from framework.process import claim_the_machine
    if not claim_the_machine("kickoff bench server", nice, rt_priority, lock_memory):
        load.kill()
        await load.wait()
        server.close()
        raise SystemExit(2)
    samples: list = []
    sampler = asyncio.ensure_future(_sample_cpu(samples, server.clock))
    stats = await server.run(duration_s + 0.5)
    sampler.cancel()
    samples.append(_cpu_sample(server.clock))
    out, _ = await load.communicate()
    server.close()
    report = json.loads(out.decode().strip().splitlines()[-1])
    return {"duration_s": duration_s, "clients": clients, "nice": nice,
            "lock_memory": lock_memory, "rt_priority": rt_priority, "cycles": stats.cycles,
            "missed_cycles": stats.missed_cycles,
            "frames_from_vision": stats.frames_from_vision,
            "frames_from_timer": stats.frames_from_timer,
            "cycle_lateness": _summary_us(stats.lateness_s),
            "vision_to_last_see": _summary_us(stats.latency_s) if stats.latency_s else None,
            "see_per_client": report["see_received"],
            "client_max_gap_ms": round(report["max_gap_s"] * 1000, 1),
            "frames_sent_by_load": report["frames_sent"],
            "stalls": stall_witness(samples, stats.missed_at),
            "com_received": core.counters["client.com"],
            "lost_clients": core.counters["client.lost"]}


def run_server_bench(args) -> int:
    results = {}
    for key, jitter, clock in (("core", 0.0, "regular camera clock (the simulator's)"),
                               ("core_jittered", JITTER_S,
                                f"camera clock jittered by up to {JITTER_S * 1e3:g} ms")):
        print(f"core: {args.frames} frames, 10 clients, {clock} ...", flush=True)
        results[key] = core = bench_core(args.frames, jitter)
        print(f"  per frame   median {core['frame']['median_us']:8.1f} us   p99 "
              f"{core['frame']['p99_us']:8.1f} us   max {core['frame']['max_us']:8.1f} us")
        for part in ("vision_to_see", "com_to_radio"):
            print(f"  {part:13} median {core[part]['median_us']:6.1f} us   p99 "
                  f"{core[part]['p99_us']:8.1f} us")
        print(f"  tracker: {core['steady_updates']} of {core['measurements_used']} measurements "
              f"on the steady-state path")
    if args.core_fuzz:
        print(f"core fuzz: {args.core_fuzz} malformed datagrams ...", flush=True)
        results["core_fuzz"] = fuzz = bench_fuzz(args.core_fuzz)
        print(f"  {fuzz['per_second']} datagrams/s, none raised; rejected: {fuzz['rejected']}")
    if args.fuzz:
        pace = f"{args.fuzz_rate:g} a second" if args.fuzz_rate else "as fast as it can"
        print(f"flood: {args.fuzz} datagrams at every port ({pace}), {args.fuzz_runs} runs, 2 "
              f"CPU burners, a legitimate client playing ...", flush=True)
        results["flood"] = flood = bench_flood(args.fuzz, args.fuzz_runs, 2, args.nice,
                                               args.rt_priority, args.lock_memory,
                                               args.fuzz_rate)
        for index, run in enumerate(flood["runs"]):
            print(f"  run {index + 1}: {run['datagrams']} datagrams in {run['flood_seconds']} s "
                  f"({run['flood_per_second']}/s): radio {run['radio_per_second']}/s, see "
                  f"{run['see_per_second']}/s, sessions lost {run['sessions_lost']}, foreign "
                  f"commands {run['foreign_commands']}, uncaught exceptions "
                  f"{run['uncaught_exceptions']}, RSS growth {run['rss_growth_mb']} MB; server "
                  f"CPU {run['server_cpu_share']:.0%}, cycles missed {run['missed_cycles']} of "
                  f"{run['cycles']}")
        median = flood["median"]
        print(f"  median: radio packets {median['radio_per_second']}/s (target >= 57), the "
              f"client's see {median['see_per_second']}/s (60), sessions lost "
              f"{median['sessions_lost']} (0), commands its client never sent "
              f"{median['foreign_commands']} (0), uncaught exceptions "
              f"{median['uncaught_exceptions']} (0), RSS growth {median.get('rss_growth_mb')} MB")
        print(f"  machine load average at the end: {flood['load_average']} (1, 5, 15 min)")
    if args.realtime > 0:
        print(f"real time: {args.realtime:g} s with 10 client processes' worth of load ...",
              flush=True)
        results["realtime"] = rt = asyncio.run(_realtime(args.realtime, 10, args.nice,
                                                         args.lock_memory, args.rt_priority))
        print(f"  {rt['cycles']} cycles, missed {rt['missed_cycles']}; frames from vision "
              f"{rt['frames_from_vision']}, from the timer {rt['frames_from_timer']}")
        if rt["vision_to_last_see"]:
            print(f"  vision datagram -> last see sent: median "
                  f"{rt['vision_to_last_see']['median_us']} us, p99 "
                  f"{rt['vision_to_last_see']['p99_us']} us")
        print(f"  cycle lateness p99 {rt['cycle_lateness']['p99_us']} us; see per client "
              f"{min(rt['see_per_client'])}-{max(rt['see_per_client'])} of "
              f"{rt['frames_sent_by_load']} frames; largest gap at a client "
              f"{rt['client_max_gap_ms']} ms; lost clients {rt['lost_clients']}")
        stalls = rt["stalls"]
        print(f"  machine: steal {stalls['total_steal_s']} s in total, median "
              f"{stalls['median_steal_ms']} ms per second; the server waiting for a CPU: "
              f"median {stalls['median_wait_ms']} ms per second; the server's major page "
              f"faults: {stalls['total_major_faults']}")
        for miss in stalls["misses"]:
            print(f"    missed at {miss['at_s']} s, {miss['late_ms']} ms late; in that second "
                  f"steal {miss['steal_ms']} ms, the server waiting for a CPU "
                  f"{miss['wait_ms']} ms, major page faults {miss['major_faults']}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=2)
    return 0


def _rss_bytes() -> int | None:
    """This process's resident memory (Linux ``/proc/self/statm``), or None."""
    try:
        with open("/proc/self/statm", encoding="ascii") as handle:
            return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def _ordinary() -> None:
    """In a child before it runs: the ordinary scheduling class at niceness 0."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        os.setpriority(os.PRIO_PROCESS, 0, 0)
    except OSError:
        pass  # not allowed: then it had no other priority to lose


def _rate(times: list[float], start: float, end: float) -> float:
    inside = sum(1 for t in times if start <= t <= end)
    return inside / (end - start) if end > start else 0.0


async def _flood_run(count: int, seed: int, burners: int, priority: tuple,
                     rate_hz: float) -> dict:
    """One run of the flood: the real-time server here; the player, the fuzzer and the
    burners in processes of their own (framework/server/fuzzload.py)."""
    from framework.radio.transport import UdpSink

    core = ServerCore(ServerConfig(), start_time=time.monotonic())
    loopback = parse_udp_url("udp://127.0.0.1:0")
    server = RealtimeServer(core, ("127.0.0.1", 0), vision=loopback,
                            referees=[(loopback, False), (loopback, True)])
    assert server.vision_sock is not None  # a vision URL was given
    vision_port = server.vision_sock.getsockname()[1]
    referee_ports = [sock.getsockname()[1] for sock, _ in server.referee_socks]
    load = [sys.executable, "-m", "framework.server.fuzzload"]
    # Every load process starts as an ordinary one: a second run's children would otherwise
    # inherit the priority the first run gave this process (two SCHED_FIFO burners would
    # take the machine from everything else).
    burning = [await asyncio.create_subprocess_exec(*load, "burn", preexec_fn=_ordinary)
               for _ in range(burners)]
    player = await asyncio.create_subprocess_exec(
        *load, "player", "--server-port", str(server.client_port), "--vision-port",
        str(vision_port), stdout=subprocess.PIPE, preexec_fn=_ordinary)
    assert player.stdout is not None
    radio_port = int((await player.stdout.readline()).decode())
    # This process (the server), after the load was started, as in the real-time run; and the
    # player, which stands for the vision computer and a client computer of a field (machines
    # of their own there): the same niceness. The fuzzer and the burners stay as started.
    from framework.process import claim_the_machine
    if not claim_the_machine("kickoff bench server", *priority):
        raise SystemExit(2)
    if priority[0]:
        os.setpriority(os.PRIO_PROCESS, player.pid, priority[0])
    if priority[1] is not None:
        os.sched_setscheduler(player.pid, os.SCHED_FIFO, os.sched_param(priority[1]))
    for team in Team:
        server.radio[team] = UdpSink("127.0.0.1", radio_port)
    uncaught: list[str] = []
    loop = asyncio.get_running_loop()
    loop.set_exception_handler(lambda _loop, context: uncaught.append(str(context)[:300]))
    serving = asyncio.ensure_future(server.run(None))
    await asyncio.sleep(2.0)  # the player connects, the filters settle, the heap warms up
    rss_before = _rss_bytes()
    cpu_before = time.process_time()
    fuzzer = await asyncio.create_subprocess_exec(
        *load, "fuzz", "--count", str(count), "--client-port", str(server.client_port),
        "--vision-port", str(vision_port), "--seed", str(seed), "--rate", str(rate_hz),
        *[arg for port in referee_ports for arg in ("--referee-port", str(port))],
        stdout=subprocess.PIPE, preexec_fn=_ordinary)
    fuzz_out, _ = await fuzzer.communicate()
    fuzzed = json.loads(fuzz_out.decode().strip().splitlines()[-1])
    rss_after = _rss_bytes()
    cpu_s = time.process_time() - cpu_before
    await asyncio.sleep(0.5)
    player.send_signal(signal.SIGTERM)
    played_out, _ = await player.communicate()
    played = json.loads(played_out.decode().strip().splitlines()[-1])
    serving.cancel()
    try:
        await serving
    except asyncio.CancelledError:
        pass
    for process in burning:
        process.kill()
        await process.wait()
    server.close()
    stats = server.stats
    start, end = fuzzed["started_at"], fuzzed["ended_at"]
    legit = [e for e in core.sessions.events if e.name == "player"]
    sees = [t for t in played["see_at"] if start <= t <= end]
    see_gap = max((b - a for a, b in zip(sees, sees[1:])), default=None)
    internal = sum(value for key, value in core.counters.items() if key.endswith(".internal"))
    return {
        "datagrams": fuzzed["sent"], "flood_seconds": fuzzed["seconds"],
        "flood_per_second": round(fuzzed["sent"] / max(fuzzed["seconds"], 1e-9)),
        "radio_per_second": round(_rate(played["radio_at"], start, end), 1),
        "see_per_second": round(_rate(played["see_at"], start, end), 1),
        "sessions_lost": sum(1 for e in legit if e.kind == "lost"),
        "player_events": [(e.kind, round(e.time_s - (start - core.start_time), 2))
                          for e in legit],
        "player_longest_see_gap_s": round(see_gap, 3) if see_gap is not None else None,
        "stalls_over_100ms": sum(1 for late in stats.lateness_s if late > 0.1),
        "foreign_commands": len(played["foreign_at"]),
        "uncaught_exceptions": len(uncaught) + internal,
        "uncaught_examples": uncaught[:3],
        "rss_growth_mb": (round((rss_after - rss_before) / 2**20, 1)
                          if rss_before is not None and rss_after is not None else None),
        "server_cpu_share": round(cpu_s / max(fuzzed["seconds"], 1e-9), 2),
        "cycles": stats.cycles, "missed_cycles": stats.missed_cycles,
        "cycle_lateness": _summary_us(stats.lateness_s) if stats.lateness_s else None,
        "radio_packets_sent": core.counters["radio.packets"],
        "sent_to_clients": {key: core.counters[key] for key in ("see.sent", "hear.sent")},
        "rejected": {key: value for key, value in sorted(core.counters.items())
                     if "rejected" in key or key.startswith("socket.")},
    }


FLOOD_FIGURES = ("radio_per_second", "see_per_second", "sessions_lost", "foreign_commands",
                 "uncaught_exceptions", "rss_growth_mb", "flood_per_second")


def bench_flood(count: int, runs: int = 3, burners: int = 2, nice: int = 0,
                rt_priority: int | None = None, lock_memory: bool = False,
                rate_hz: float = 0.0) -> dict:
    """``--fuzz N``: ``runs`` runs of N flooding datagrams while ``burners`` processes keep the
    CPUs busy and a legitimate client plays; the median of each figure over the runs. The
    priority options apply to the server (this process) as in the real-time run."""
    logging.getLogger("kickoff.server").setLevel(logging.ERROR)
    priority = (nice, rt_priority, lock_memory)
    results = [asyncio.run(_flood_run(count, seed, burners, priority, rate_hz))
               for seed in range(runs)]
    medians = {name: statistics.median(r[name] for r in results if r[name] is not None)
               for name in FLOOD_FIGURES if any(r[name] is not None for r in results)}
    return {"runs": results, "median": medians, "count": count, "burners": burners,
            "nice": nice, "rt_priority": rt_priority, "lock_memory": lock_memory,
            "rate_hz": rate_hz,
            "load_average": _load_average()}


def _load_average() -> list[float] | None:
    try:
        with open("/proc/loadavg", encoding="ascii") as handle:
            return [float(value) for value in handle.read().split()[:3]]
    except (OSError, ValueError):
        return None
