"""``irc5_egm_simulator``: a fake IRC5 that streams a joint log as EGM datagrams.

It sends what a controller running ``EGMStreamStart`` sends: one encoded
``EgmRobot`` every 4 ms (250 Hz) to host:port, joints in degrees, the
controller clock in feedBack.time and header.tm, header.seqno counting up.
The IRC5's own logs are irregular (0.01-0.16 s), so the log is first
resampled onto the 4 ms grid exactly as ``slip_replay_node`` does for
``replay.resample_rate``: positions of its offline smoothing spline at the
tolerance ``slip-monitor analyze`` picks (slip_monitor.logs.resample). A
robot's feedback is that smooth; straight lines between the logged samples
would show the monitor kinks no robot makes. No ROS needed.

    irc5_egm_simulator data/experiments/UD-7.csv --port 6510 --loop --duration 60

``--rate-factor 2`` plays the motion twice as fast: a datagram still holds
the next 4 ms grid sample, but datagrams go out every 2 ms and the
controller clock advances 2 ms per datagram, as for a robot that really
moved twice as fast.
"""

import argparse
import socket
import sys
import time
from pathlib import Path

from slip_monitor.egm.wire import encode_egm_robot
from slip_monitor.logs.joint_log import N_ARM_JOINTS
from slip_monitor.logs.replay_schedule import load_replay_source
from slip_monitor.logs.resample import resample_source
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.settings import node_defaults
from slip_monitor.units import NS_PER_S

EGM_PERIOD_S = 0.004
# Past this much lateness the sender starts its schedule afresh instead of
# bursting datagrams to catch up: a controller never sends a backlog.
MAX_LATENESS_S = 0.1


def egm_stream(path, params=None):
    """The arm joints of a joint log (CSV or bag) as the controller streams them: a ResampledSource.

    Its source holds stamps_ns (K,) on the 4 ms grid from the log's first
    sample and positions (K, 6) [rad], the offline spline's, as
    slip_monitor.logs.resample.resample_source makes them (params: model
    Params for the tolerance of a log without ``motion`` metadata; default
    the package's parameter file). Raises ValueError naming the file.
    """
    names = node_defaults('replay')['joint_names'][:N_ARM_JOINTS]
    return resample_source(load_replay_source(path, names), 1.0 / EGM_PERIOD_S, params)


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
    parser.add_argument('log', type=Path, help='joint log (CSV, see data/README.md, or a rosbag2 bag)')
    parser.add_argument('--params', type=Path, default=None,
                        help='parameter file whose estimation.tolerance_pct fits a log without motion metadata '
                             '(default the thesis set-up, as slip-monitor analyze)')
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
        resampled = egm_stream(args.log, load_params(args.params or default_params_path()))
    except ValueError as err:
        print(f'irc5_egm_simulator: {err}', file=sys.stderr)
        return 2
    print(f'irc5_egm_simulator: {args.log}: {resampled.describe()}', file=sys.stderr)
    period_s = EGM_PERIOD_S / args.rate_factor
    datagrams = (data for _, data in egm_datagrams(
        resampled.source.positions, clock_start_ns=int(args.clock_start * NS_PER_S),
        period_ns=int(round(period_s * NS_PER_S)),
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
