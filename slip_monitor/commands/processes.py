"""The package's nodes as child processes of a command, a benchmark or a test: started, and stopped cleanly.

:func:`start_process` runs one of the package's executables
(:func:`slip_monitor.share.executable`: lib/slip_monitor when installed,
else PATH) in its own session, so that a Ctrl-C at the terminal reaches the
parent alone, which then stops each child with :func:`stop_process`: SIGINT, the
nodes' clean shutdown, then SIGKILL if it has not ended in time. A parent
that is killed (SIGKILL, a test's timeout) cannot stop them: on Linux each
child then gets the SIGINT from the kernel, when the parent dies. Free of
ROS; :func:`localhost_discovery` sets how the children and the parent's own
rclpy find each other.
"""

import ctypes
import os
import signal
import subprocess
import sys

from slip_monitor.share import executable

DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
# [s] A node's clean shutdown (its last publishes, rclpy's shutdown) takes well under a second; this leaves
# room for a loaded machine before the kill.
STOP_TIMEOUT = 10.0
# prctl(2)'s option: the signal a child gets when the thread that started it ends.
PR_SET_PDEATHSIG = 1
# Looked up once here: the child may only make the call, between fork and exec.
_prctl = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith('linux') else None


def _interrupt_when_the_parent_dies():
    _prctl(PR_SET_PDEATHSIG, signal.SIGINT)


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
                            text=True, start_new_session=True,
                            preexec_fn=_interrupt_when_the_parent_dies if _prctl is not None else None)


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
