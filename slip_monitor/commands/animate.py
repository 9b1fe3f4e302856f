"""``slip-monitor animate LOG``: gripper, ball and friction ellipsoids over a log (3.8.5, Figure 3.6)."""

from pathlib import Path

from slip_monitor.commands.analyze import add_log_arguments, load_analysis
from slip_monitor.report.animation import animate_analysis


def _size(text):
    width, sep, height = text.partition('x')
    try:
        return int(width), int(height)
    except ValueError:
        raise ValueError(f'--size={text!r}; expected WIDTHxHEIGHT in pixels, e.g. 640x480') from None


def register(subparsers):
    parser = subparsers.add_parser(
        'animate', help='animate the gripper, the ball and the friction ellipsoids (Figure 3.6)',
        description='Run the model over a log and write an animation (GIF; MP4 when ffmpeg is installed) of '
                    'the fingers, the ball and the friction ellipsoids scaled by the normal force.')
    add_log_arguments(parser)
    parser.add_argument('--out', type=Path, required=True, metavar='FILE', help='output .gif or .mp4')
    parser.add_argument('--fps', type=float, default=20.0, help='frames per second (default 20)')
    parser.add_argument('--speed', type=float, default=1.0,
                        help='log seconds per second of video (default 1: real time)')
    parser.add_argument('--start', type=float, metavar='S',
                        help='first frame, seconds since the motion start (default: the log\'s start)')
    parser.add_argument('--duration', type=float, metavar='S', help='log seconds to show (default: all)')
    parser.add_argument('--size', default='640x480', metavar='WxH', help='frame size in pixels (default 640x480)')
    parser.set_defaults(func=run)


def run(args):
    size = _size(args.size)
    analysis, params, _ = load_analysis(args)
    start = None if args.start is None else analysis.motion_start + args.start
    animate_analysis(analysis, args.out, params, fps=args.fps, speed=args.speed, start=start,
                     duration=args.duration, size_px=size)
    print(f'wrote {args.out}')
    return 0
