"""The frame rate: the one clock every part of Kickoff shares.

SSL-Vision sends a frame 60 times a second; the server answers each with a ``see`` to every
client and sends one radio packet per team, and the robots' communication task runs at the same
rate (seed section 3.2: every 16.7 ms). The simulator advances one frame per step, the lockstep
and real-time adapters wait one frame period, and the benchmarks feed vision at this rate.
"""

from __future__ import annotations

FRAME_RATE_HZ = 60
"""Frames (SSL-Vision packets, radio packets per team, ``see`` messages) per second."""

FRAME_PERIOD_S = 1.0 / FRAME_RATE_HZ
"""The time between two frames (s): 16.7 ms."""
