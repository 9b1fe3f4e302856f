"""``irc5_egm_simulator``: a fake IRC5 that streams a joint log as EGM datagrams.

It sends what a controller running ``EGMStreamStart`` sends: one encoded
``EgmRobot`` every 4 ms (250 Hz) to host:port, joints in degrees, the
controller clock in feedBack.time and header.tm, header.seqno counting up.
The log's arm joints are linearly interpolated onto a 4 ms grid first, since
the IRC5's own logs are irregular (0.01-0.16 s). No ROS needed.

    irc5_egm_simulator data/ud5.csv --port 6510 --loop --duration 60

``--rate-factor 2`` plays the motion twice as fast: a datagram still holds
the next 4 ms grid sample, but datagrams go out every 2 ms and the
controller clock advances 2 ms per datagram, as for a robot that really
moved twice as fast.
"""

import argparse
import socket
import sys
import time

import numpy as np

from msg_bridge.egm import encode_egm_robot
from slip_monitor.logs.joint_log import N_ARM_JOINTS, LogFormatError, read_joint_log

EGM_PERIOD_S = 0.004
# Past this much lateness the sender starts its schedule afresh instead of
# bursting datagrams to catch up: a controller never sends a backlog.
MAX_LATENESS_S = 0.1


def resample_to_egm_grid(t, q, period_s=EGM_PERIOD_S):
    """Arm joints of a log on the EGM grid t0, t0 + period, ... <= t[-1].

    t: (T,) strictly increasing [s]; q: (T, 7) or (T, 6), only the first six
    columns (the arm, rad) are used. Returns t_grid (K,) [s] and q_grid (K, 6)
    [rad], each joint interpolated linearly.

    Example: t [0, 0.01], q1 [0, 1] -> t_grid [0, 0.004, 0.008],
    q_grid[:, 0] [0, 0.4, 0.8].
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or t.size < 1 or q.ndim != 2 or q.shape[0] != t.size or q.shape[1] < N_ARM_JOINTS:
        raise ValueError(f'resample_to_egm_grid: t.shape={t.shape}, q.shape={q.shape}; '
                         f'expected (T,) and (T, >= {N_ARM_JOINTS}) with T >= 1')
    if not period_s > 0:
        raise ValueError(f'resample_to_egm_grid: period_s={period_s}; expected > 0')
    if np.any(np.diff(t) <= 0):
        raise ValueError('resample_to_egm_grid: t must strictly increase')
    # The small allowance keeps a grid point that lands on t[-1] despite rounding.
    steps = int(np.floor((t[-1] - t[0]) / period_s + 1e-9))
    t_grid = t[0] + period_s * np.arange(steps + 1)
    q_grid = np.column_stack([np.interp(t_grid, t, q[:, j]) for j in range(N_ARM_JOINTS)])
    return t_grid, q_grid


def egm_datagrams(q_grid, clock_start_ns=0, period_ns=4_000_000, seqno_start=0, loop=False):
    """Yield (robot_time_ns, datagram bytes) for each row of q_grid (K, n) [rad].

    The controller clock starts at clock_start_ns and advances period_ns per
    datagram; seqno counts up from seqno_start. With loop, the rows repeat
    for ever, clock and seqno still counting up.
    """
    k = 0
    while True:
        for row in q_grid:
            robot_ns = clock_start_ns + k * period_ns
            yield robot_ns, encode_egm_robot(seqno_start + k, robot_ns, row)
            k += 1
        if not loop:
            return


def stream(sock, address, datagrams, period_s, max_count=None, max_duration_s=None):
    """Send ``datagrams`` (bytes) through ``sock`` to ``address`` every ``period_s``.

    Stops when the iterator ends, after max_count datagrams or after
    max_duration_s seconds. Returns (count sent, seconds taken).
    """
    start = time.perf_counter()
    due = start
    sent = 0
    for data in datagrams:
        if max_count is not None and sent >= max_count:
            break
        now = time.perf_counter()
        if max_duration_s is not None and now - start >= max_duration_s:
            break
        if due > now:
            time.sleep(due - now)
        elif now - due > MAX_LATENESS_S:
            due = now
        sock.sendto(data, address)
        sent += 1
        due += period_s
    return sent, time.perf_counter() - start


def build_parser():
    parser = argparse.ArgumentParser(
        prog='irc5_egm_simulator',
        description='Stream a joint log as ABB EGM EgmRobot datagrams over UDP, as an IRC5 does.')
    parser.add_argument('log', help='joint log (CSV, see data/README.md)')
    parser.add_argument('--host', default='127.0.0.1', help='bridge address (default %(default)s)')
    parser.add_argument('--port', type=int, default=6510, help='bridge UDP port (default %(default)s)')
    parser.add_argument('--source', default='', help='local address to send from (default: any)')
    parser.add_argument('--rate-factor', type=float, default=1.0,
                        help='motion speed-up; datagrams go out at 250 Hz x factor (default %(default)s)')
    parser.add_argument('--loop', action='store_true', help='start the log over at its end')
    parser.add_argument('--duration', type=float, default=None, help='stop after this many seconds')
    parser.add_argument('--count', type=int, default=None, help='stop after this many datagrams')
    parser.add_argument('--clock-start', type=float, default=1000.0,
                        help='controller clock at the first datagram [s] (default %(default)s)')
    parser.add_argument('--seqno-start', type=int, default=0, help='first header.seqno (default %(default)s)')
    return parser


def _check_args(args):
    if not 1 <= args.port <= 65535:
        raise ValueError(f'--port={args.port}; expected 1 <= port <= 65535')
    if not 0.01 <= args.rate_factor <= 100:
        raise ValueError(f'--rate-factor={args.rate_factor}; expected 0.01 <= rate-factor <= 100')
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f'--duration={args.duration}; expected > 0 s')
    if args.count is not None and args.count < 1:
        raise ValueError(f'--count={args.count}; expected >= 1')
    if not args.clock_start >= 0:
        raise ValueError(f'--clock-start={args.clock_start}; expected >= 0 s')
    if not 0 <= args.seqno_start < 2 ** 32:
        raise ValueError(f'--seqno-start={args.seqno_start}; expected 0 <= seqno-start < 2**32')


def main(argv=None):
    """Console script entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        _check_args(args)
        log = read_joint_log(args.log)
        _, q_grid = resample_to_egm_grid(log.t, log.q)
    except (ValueError, LogFormatError) as err:
        print(f'irc5_egm_simulator: {err}', file=sys.stderr)
        return 2
    period_s = EGM_PERIOD_S / args.rate_factor
    datagrams = (data for _, data in egm_datagrams(
        q_grid, clock_start_ns=int(args.clock_start * 1e9), period_ns=int(round(period_s * 1e9)),
        seqno_start=args.seqno_start, loop=args.loop))
    try:
        family = socket.getaddrinfo(args.host, args.port, type=socket.SOCK_DGRAM)[0][0]
        with socket.socket(family, socket.SOCK_DGRAM) as sock:
            if args.source:
                sock.bind((args.source, 0))
            sent, took = stream(sock, (args.host, args.port), datagrams, period_s, args.count, args.duration)
    except KeyboardInterrupt:
        return 0
    except OSError as err:
        print(f'irc5_egm_simulator: {args.host}:{args.port}: {err}', file=sys.stderr)
        return 1
    print(f'irc5_egm_simulator: sent {sent} datagrams in {took:.2f} s '
          f'({sent / took if took > 0 else 0.0:.1f} Hz) to {args.host}:{args.port}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
