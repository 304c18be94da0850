#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Stream a sine on every joint to sslbpinn-fw and print the arm's state as it comes back.

The runtime's configuration needs [trajectory] source = "stream" with udp = the --address here,
and [telemetry] udp = the --state address here (docs/live-link.md). Each set-point datagram is

    {"t": <time.monotonic()>, "seq": n, "q": [...], "qd": [...]}

with q_j = centre_j + A r(x) sin(2 pi F x), x = t - t0, and its derivative qd_j; the envelope r
rises smoothly from 0 to 1 over --ramp seconds, so the stream starts at the centre at rest and
the runtime's approach to it (and the lag it sets) is short when the centre is the arm's pose.
The state datagrams the runtime sends back are printed a few times a second: t, state, per-joint
q and q_d, |e|. Standard library only.

    examples/stream_sine.py --joints 2 --amplitude 0.3 --frequency 0.25 --duration 20
"""

import argparse
import json
import math
import select
import socket
import sys
import time


def endpoint(text):
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f'"{text}": an IPv4 address and port, e.g. "127.0.0.1:9871"')
    return ("127.0.0.1" if host == "localhost" else host, int(port))


def numbers(text):
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f'"{text}": comma-separated numbers, e.g. "0.1,-0.2"') from None


def positive(text):
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{text}: a number > 0")
    return v


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--joints", type=int, default=2, help="number of joints, 1 to 8 (default 2)")
    p.add_argument("--amplitude", type=float, default=0.2, help="A [rad] (default 0.2)")
    p.add_argument("--frequency", type=float, default=0.5, help="F [Hz] (default 0.5)")
    p.add_argument("--rate", type=positive, default=100.0, help="set-points per second (default 100)")
    p.add_argument("--duration", type=positive, default=10.0, help="how long to stream [s] (default 10)")
    p.add_argument("--ramp", type=float, default=2.0,
                   help="seconds over which the amplitude rises from 0 (default 2; 0: at once)")
    p.add_argument("--centre", type=numbers, help="centre pose q1,..,qN [rad] (default zeros)")
    p.add_argument("--address", type=endpoint, default="127.0.0.1:9871",
                   help="where the runtime receives set-points (trajectory.udp; default 127.0.0.1:9871)")
    p.add_argument("--state", type=endpoint, default="127.0.0.1:9870",
                   help="where to receive the runtime's state (telemetry.udp; default 127.0.0.1:9870)")
    p.add_argument("--print-rate", type=positive, default=4.0, help="state lines per second (default 4)")
    a = p.parse_args(argv)

    if not 1 <= a.joints <= 8:
        p.error(f"--joints {a.joints}: 1 to 8")
    centre = a.centre if a.centre is not None else [0.0] * a.joints
    if len(centre) != a.joints:
        p.error(f"--centre has {len(centre)} values for {a.joints} joints")

    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        rx.bind(a.state)
    except OSError as e:
        sys.exit(f"cannot receive the state on {a.state[0]}:{a.state[1]}: {e.strerror}")
    rx.setblocking(False)

    w = 2.0 * math.pi * a.frequency
    period = 1.0 / a.rate
    t0 = time.monotonic()
    next_send = t0
    next_print = t0
    seq = 0
    sent = received = 0
    latest = None
    try:
        while True:
            now = time.monotonic()
            if now - t0 >= a.duration:
                break
            if now >= next_send:
                x = now - t0
                env, denv = envelope(x, a.ramp)
                q = [c + a.amplitude * env * math.sin(w * x) for c in centre]
                qd = [a.amplitude * (denv * math.sin(w * x) + env * w * math.cos(w * x))] * a.joints
                msg = {"t": now, "seq": seq, "q": q, "qd": qd}
                try:
                    tx.sendto(json.dumps(msg).encode(), a.address)
                    sent += 1
                except OSError as e:
                    print(f"send: {e.strerror}", file=sys.stderr)
                seq += 1
                next_send += period
                if next_send < now:  # fell behind (a stalled process): no burst of catch-up sends
                    next_send = now + period
            # Everything the runtime sent since the last look; keep the newest.
            while True:
                try:
                    data = rx.recv(65536)
                except BlockingIOError:
                    break
                received += 1
                try:
                    latest = json.loads(data)
                except ValueError:
                    print("state: not JSON", file=sys.stderr)
            if now >= next_print:
                next_print += 1.0 / a.print_rate
                if latest is None:
                    print(f"{now - t0:7.2f} s  no state yet (sent {sent})")
                else:
                    joints = " ".join(
                        f"{name} q {fmt(j.get('q'))} q_d {fmt(j.get('q_d'))}"
                        for name, j in latest.get("joints", {}).items())
                    print(f"t {fmt(latest.get('t'))} {latest.get('state', '?'):9s} {joints}  |e| {fmt(latest.get('e'))}")
            wait = max(0.0, min(next_send, next_print) - time.monotonic())
            select.select([rx], [], [], wait)
    except KeyboardInterrupt:
        pass
    print(f"sent {sent} set-points, received {received} state datagrams")
    return 0


def envelope(x, ramp):
    """(r, dr/dx): 0.5 (1 - cos(pi x / ramp)) over the ramp, then 1."""
    if ramp <= 0 or x >= ramp:
        return 1.0, 0.0
    return 0.5 * (1.0 - math.cos(math.pi * x / ramp)), 0.5 * math.pi / ramp * math.sin(math.pi * x / ramp)


def fmt(v):
    return "null" if v is None else f"{v:8.4f}"


if __name__ == "__main__":
    sys.exit(main())
