"""One ROS session of a command, a benchmark or a test: this process's rclpy node, the nodes it starts, its waits.

:class:`RosSession` is a context manager: on entry rclpy and a node of this
process (localhost discovery, :func:`~slip_monitor.commands.processes.localhost_discovery`);
:meth:`RosSession.start` runs one of the package's executables as a child
process; on exit, on every path (an exception, a Ctrl-C), each child is
stopped, the node destroyed and rclpy shut down. Waits spin the node until
a condition holds (:func:`spin_until`), each with a deadline and a name
for what it waits for; they end at once when a child they watch exits. A
node's start-up is waited for by its readiness (its topic appearing, a
first answer), under the generous cap :data:`READY_CAP`: the first start
after an install compiles the model, which takes far longer than a start
from the compiled cache.
"""

import subprocess
import time

import rclpy
from rclpy.node import Node

from slip_monitor.commands.processes import localhost_discovery, start_process, stop_process

# [s] How long one spin waits for work before the condition is checked again.
SPIN_STEP = 0.05
# [s] The cap of a wait for a node's readiness: a start from the compiled cache takes seconds, the first one after
# an install compiles the model (about 30 s on an idle 2-core machine); this leaves room for a loaded one.
READY_CAP = 300.0


class WaitFailed(RuntimeError):
    """A wait ended without its condition: its deadline passed, or a child process it watched exited."""


def wait_until(predicate, timeout, what, watch=(), pause=None):
    """Call pause() (default: sleep SPIN_STEP) until predicate() holds.

    :param timeout: [s] the deadline, from now.
    :param what: what is waited for, as the error names it ("the monitor's ~/state").
    :param watch: child processes (subprocess.Popen) that must keep running: the wait ends with
        WaitFailed as soon as one exits, with what it printed when started with output=PIPE.
    :param pause: what to do between checks: spin a node (:func:`spin_until`), or the default sleep for a
        node that another thread spins.
    :raises WaitFailed: naming `what` when the deadline passed or a watched process exited.
    """
    deadline = time.monotonic() + timeout
    while not predicate():
        for process in watch:
            if process.poll() is not None:
                raise WaitFailed(f'{process.args[0]} exited ({process.returncode}) while waiting for {what}:\n'
                                 f'{stop_process(process)}')
        if time.monotonic() > deadline:
            raise WaitFailed(f'timed out after {timeout:g} s waiting for {what}')
        if pause is None:
            time.sleep(SPIN_STEP)
        else:
            pause()


def spin_until(node, predicate, timeout, what, watch=(), step=SPIN_STEP):
    """Spin node (each spin waiting at most step [s] for work) until predicate() holds: :func:`wait_until`."""
    wait_until(predicate, timeout, what, watch, lambda: rclpy.spin_once(node, timeout_sec=step))


def spin_for(node, seconds, step=SPIN_STEP):
    """Spin node for `seconds` [s] of wall time, handling what comes."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=min(step, max(end - time.monotonic(), 0.0)))


class RosSession:
    """rclpy, a node of this process and the child processes started in it, torn down together.

    >>> with RosSession('slip_demo_listener', namespace='/slip_demo') as session:   # doctest: +SKIP
    ...     monitor = session.start(['slip_monitor_node', '--ros-args', '-r', '__ns:=/slip_demo'])
    ...     session.wait_ready(lambda: session.node.count_publishers('slip_monitor/state'), 'the monitor')

    node_name, namespace: the node's. A subclass or a caller adds the
    node's subscriptions and publishers after entry.
    """

    def __init__(self, node_name, namespace=None, step=SPIN_STEP):
        self.node_name, self.namespace, self.step = node_name, namespace, step
        self.node = None
        self.processes = []

    def __enter__(self):
        localhost_discovery()
        rclpy.init(args=[])
        try:
            self.node = Node(self.node_name, **({'namespace': self.namespace} if self.namespace else {}))
        except BaseException:
            rclpy.try_shutdown()
            raise
        return self

    def __exit__(self, *exc_info):
        self.close()
        return False

    def close(self):
        """Stop every child still running, destroy the node, shut rclpy down (each step even if one before failed)."""
        try:
            for process in self.processes:
                stop_process(process)
        finally:
            if self.node is not None:
                self.node.destroy_node()
                self.node = None
            rclpy.try_shutdown()

    def start(self, command, output=subprocess.PIPE):
        """One of the package's executables as a child of this session (processes.start_process); the Popen."""
        process = start_process(command, output)
        self.processes.append(process)
        return process

    def stop(self, process):
        """Stop one child now (processes.stop_process): what it printed, when started with output=PIPE."""
        return stop_process(process)

    def spin_until(self, predicate, timeout, what, watch=None):
        """:func:`spin_until` on the session's node, watching every child unless `watch` names some (or none: ())."""
        spin_until(self.node, predicate, timeout, what, self.processes if watch is None else watch, self.step)

    def wait_ready(self, predicate, what, watch=None, cap=READY_CAP):
        """Wait for started nodes to be ready (predicate: their topics there, a first message in) under `cap` [s]."""
        self.spin_until(predicate, cap, what, watch)

    def spin_for(self, seconds):
        """Spin the session's node for `seconds` [s]."""
        spin_for(self.node, seconds, self.step)
