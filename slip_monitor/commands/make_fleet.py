"""``slip-monitor make-fleet DIR --logs N``: N varied SYNTHETIC bags, a few broken, to try ``fleet`` on."""

from pathlib import Path

from slip_monitor.fleet.make import make_fleet


def register(subparsers):
    parser = subparsers.add_parser('make-fleet', help='write a SYNTHETIC fleet of bags (some slip, a few broken)',
                                   description=__doc__)
    parser.add_argument('out', type=Path, metavar='DIR', help='folder to write the bags into')
    parser.add_argument('--logs', type=int, required=True, metavar='N', help='number of bags')
    parser.add_argument('--duration', type=float, default=4.0, metavar='S', help='seconds of each motion (default 4)')
    parser.add_argument('--days', type=int, default=7, help='days the bags are stamped over (default 7)')
    parser.add_argument('--broken', type=int, metavar='K', help='broken files among them (default 1 in 50, >= 4)')
    parser.add_argument('--seed', type=int, default=0, help='random seed (default 0)')
    parser.set_defaults(func=run)


def run(args):
    made = make_fleet(args.out, args.logs, duration=args.duration, days=args.days, seed=args.seed,
                      broken=args.broken)
    broken = sum(m.broken for m in made)
    print(f'{args.out}: {len(made)} SYNTHETIC bags ({broken} broken on purpose)')
    return 0
