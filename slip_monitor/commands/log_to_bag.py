"""``slip-monitor log-to-bag``: a CSV joint log as a rosbag2 bag, for ``ros2 bag play`` elsewhere.

    slip-monitor log-to-bag data/synthetic/updown_chirp_SYNTHETIC.csv /tmp/updown --storage mcap

Writes sensor_msgs/JointState messages (q1..q6 [rad] and the finger gap q7
[m]) stamped with the log's times plus ``--start``, on ``--topic``. The log's
``# key: value`` metadata (experiment, motion, motion_start_s, ...) becomes
the bag's rosbag2 custom_data, so ``slip-monitor analyze BAG`` and the
replay read it as they read the CSV's.
"""

from pathlib import Path

import numpy as np

from slip_monitor.logs.bag import STORAGES, write_joint_bag
from slip_monitor.logs.joint_log import read_joint_log
from slip_monitor.settings import node_defaults
from slip_monitor.units import NS_PER_S


def register(subparsers):
    defaults = node_defaults('replay')
    parser = subparsers.add_parser('log-to-bag', help='write a CSV joint log as a rosbag2 bag (JointState)',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('log', type=Path, help='CSV joint log (data/README.md)')
    parser.add_argument('bag', type=Path, help='bag folder to create (must not exist)')
    parser.add_argument('--storage', choices=sorted(STORAGES), default='mcap', help='default mcap')
    parser.add_argument('--topic', default=defaults['bag_topic'], help=f'default {defaults["bag_topic"]}')
    parser.add_argument('--joint-names', nargs=6, default=defaults['joint_names'], metavar='NAME',
                        help=f'names of q1..q6 (default {" ".join(defaults["joint_names"])})')
    parser.add_argument('--gripper-joint', default=defaults['gripper_joint'],
                        help=f"name of q7, '' leaves it out (default {defaults['gripper_joint']})")
    parser.add_argument('--start', type=float, default=0.0, metavar='SECONDS',
                        help='added to the log times for the stamps, >= 0 (default 0)')
    parser.set_defaults(func=run)


def run(args):
    if args.start < 0:
        raise ValueError(f'--start={args.start}; expected >= 0 (ROS time cannot be negative)')
    log = read_joint_log(args.log)
    names = list(args.joint_names) + ([args.gripper_joint] if args.gripper_joint else [])
    stamps_ns = np.round((log.t + args.start) * NS_PER_S).astype(np.int64)
    write_joint_bag(args.bag, stamps_ns, names, log.q[:, :len(names)], topic=args.topic, storage=args.storage,
                    meta=log.meta)
    print(f'{args.bag}: {len(stamps_ns)} JointState messages on {args.topic} ({args.storage}), '
          f'{log.t[-1] - log.t[0]:.3f} s from {args.log}; {len(log.meta)} metadata entries as custom_data')
    return 0
