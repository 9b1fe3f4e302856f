"""The ``main()`` every node of this package shares.

Strip the ROS arguments, then argparse (so ``--ros-args`` never reaches it);
KeyboardInterrupt and ExternalShutdownException end it quietly; ``finally`` try_shutdown.
"""

import argparse
import gc
import re
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args

from msg_bridge.parameters import check_unknown_parameters
from slip_monitor.warm_up import cold_cache_note


def run_node(prog, description, epilog, make_node, spin=rclpy.spin, args=None, compiles_model=False):
    """Parse the non-ROS arguments (only --help), build the node and spin it.

    make_node: () -> Node, raising ValueError for bad settings (printed,
    exit 2); parameters given to the node that it never declared are named
    in a warning (exit 2 with a true ``*.strict_parameters``); spin:
    (node) -> None, rclpy.spin unless the node ends itself; compiles_model:
    the node runs the compiled model at start-up, so it says at once when
    that will compile it first (slip_monitor.warm_up.cold_cache_note).
    Returns the exit code.
    """
    args = sys.argv if args is None else args
    try:
        non_ros = remove_ros_args(args)[1:]
    except RuntimeError as err:  # rclpy's RCLInvalidROSArgsError, a RuntimeError
        print(f'{prog}: {ros_args_error(err)}', file=sys.stderr)
        return 2
    argparse.ArgumentParser(prog=prog, description=description, epilog=epilog).parse_args(non_ros)
    rclpy.init(args=args)
    note = cold_cache_note() if compiles_model else ''
    if note:
        rclpy.logging.get_logger(prog).info(note)
    node = None
    try:
        node = make_node()
        check_unknown_parameters(node)
        # What start-up made (the compiled model, the robot, message types) lives as long as the node: frozen out
        # of the collector, so a full collection never scans it (65 ms for the monitor, a stalled sample).
        gc.collect()
        gc.freeze()
    except ValueError as err:
        print(f'{prog}: {err}', file=sys.stderr)
        _end(node)
        return 2
    # Ctrl-C while the node starts (the model compiles, a URDF is awaited) ends it as quietly as while it spins.
    except (KeyboardInterrupt, ExternalShutdownException):
        _end(node)
        return 0
    try:
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        _end(node)
    return 0


def _end(node):
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()


# rcl appends the C source location of each layer of an error (", at /path/file.c:123").
_SOURCE_LOCATION = re.compile(r',? at \S+\.c:\d+')
_ROS_ARGS_PREFIX = 'Failed to parse ROS arguments: '
# What rcl says when it has nothing to add.
_EMPTY_DETAIL = '. Error: error not set'


def ros_args_error(err):
    """The message rcl gives for unparsable ROS arguments, as one line without its C source locations.

    run_node prints it and exits 2 for an empty ``-p name:=``, a missing or
    malformed ``--params-file``, a bad remap: rcl's own error would be a
    traceback.

    >>> ros_args_error(RuntimeError("Failed to parse ROS arguments: Couldn't parse remap rule: '-r bad'. "
    ...                             "Error: Expected lexeme, at /src/rcl/lexer.c:239, at /src/rcl/arguments.c:380"))
    "invalid ROS arguments: Couldn't parse remap rule: '-r bad'. Error: Expected lexeme"
    """
    text = _SOURCE_LOCATION.sub('', ' '.join(str(err).split())).removeprefix(_ROS_ARGS_PREFIX)
    return 'invalid ROS arguments: ' + text.replace(_EMPTY_DETAIL, '')
