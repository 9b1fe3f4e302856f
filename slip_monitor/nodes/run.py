"""The ``main()`` every node of this package shares.

Strip the ROS arguments, then argparse (so ``--ros-args`` never reaches it);
KeyboardInterrupt and ExternalShutdownException end it quietly; ``finally`` try_shutdown.
"""

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args


def run_node(prog, description, epilog, make_node, spin=rclpy.spin, args=None):
    """Parse the non-ROS arguments (only --help), build the node and spin it.

    make_node: () -> Node, raising ValueError for bad settings (printed,
    exit 2); spin: (node) -> None, rclpy.spin unless the node ends itself.
    Returns the exit code.
    """
    args = sys.argv if args is None else args
    argparse.ArgumentParser(prog=prog, description=description, epilog=epilog).parse_args(remove_ros_args(args)[1:])
    rclpy.init(args=args)
    try:
        node = make_node()
    except ValueError as err:
        print(f'{prog}: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
