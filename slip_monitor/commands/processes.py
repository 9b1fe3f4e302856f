"""The package's nodes as child processes of a command, a benchmark or a test: started, and stopped cleanly.

:func:`start_process` runs one of the package's executables
(:func:`slip_monitor.share.executable`: lib/slip_monitor when installed,
else PATH) in its own session, so that a Ctrl-C at the terminal reaches the
parent alone, which then stops each child with :func:`stop_process`: SIGINT, the
nodes' clean shutdown, then SIGKILL if it has not ended in time. Free of
ROS; :func:`localhost_discovery` sets how the children and the parent's own
rclpy find each other.
"""

import os
import signal
import subprocess

from slip_monitor.share import executable

DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
# [s] A node's clean shutdown (its last publishes, rclpy's shutdown) takes well under a second; this leaves
# room for a loaded machine before the kill.
STOP_TIMEOUT = 10.0


def localhost_discovery():
    """ROS discovery on this machine only, unless ROS_AUTOMATIC_DISCOVERY_RANGE is already set.

    Set in os.environ, so this process's rclpy and every child started
    after it discover the same way.
    """
    os.environ.setdefault(DISCOVERY_RANGE, 'LOCALHOST')


def start_process(command, output=subprocess.PIPE):
    """One of the package's executables as its own process, with this process's environment.

    :param command: [executable name, *arguments], e.g.
        ``['slip_monitor_node', '--ros-args', '-p', 'use_sim_time:=true']``.
    :param output: where its stdout and stderr go: PIPE (the default; :func:`stop_process`
        returns the text), an open file, or subprocess.DEVNULL.
    :return: the subprocess.Popen.
    """
    return subprocess.Popen([executable(command[0]), *command[1:]], stdout=output, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)


def stop_process(process, timeout=STOP_TIMEOUT):
    """Stop a started process, if it still runs: SIGINT, then SIGKILL after timeout [s].

    :return: what it printed, when started with output=PIPE; else ''.
    """
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.stdout.read() if process.stdout else ''
