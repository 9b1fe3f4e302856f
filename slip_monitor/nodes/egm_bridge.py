"""The ``irc5_egm_bridge`` node: EGM datagrams from an ABB IRC5 in, JointState out.

Passive: it only listens. A thread of its own blocks on the UDP socket,
stamps, decodes, counts and publishes each datagram (all bookkeeping is
:class:`slip_monitor.egm.stream.EgmInput`), so spinning never waits on the network.
The executor keeps the diagnostics timer and parameter services. Handing
each datagram to the executor instead (a guard condition per datagram)
cost about 0.2 ms of CPU per wake-up in rclpy's Python executor, nearly a
fifth of a core at 250 Hz; rclpy publishers may be used from any thread.

Publishes ``joint_states`` (sensor_msgs/JointState, rad) and ``/diagnostics``
(one status: counts received / published / dropped by reason, datagrams
lost in the kernel's receive buffer, sequence gaps and reorders, input
rate, clock offset). Settings are the ``egm_bridge.*`` parameters
(slip_monitor.settings.EgmBridgeSettings, defaults in config/nodes.yaml).

    irc5_egm_bridge --ros-args -p egm_bridge.bind_address:=0.0.0.0 -p egm_bridge.allowed_sender:=192.168.125.1
"""

import os
import socket
import sys
import threading

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.joint_state import joint_state_from_arrays
from msg_bridge.parameters import declare_section
from slip_monitor.egm.kernel import ANCILLARY_BYTES, SO_RXQ_OVFL, proc_udp_drops, receive_buffer_drops
from slip_monitor.egm.stream import EgmInput
from slip_monitor.nodes.run import run_node
from slip_monitor.settings import EgmBridgeSettings, node_defaults

NODE_NAME = 'irc5_egm_bridge'
# An EgmRobot datagram is a few hundred bytes; the largest UDP payload fits anyway.
RECEIVE_BYTES = 65535
# How often the receive thread looks up from the socket to see whether the
# node is being destroyed.
SHUTDOWN_POLL_S = 0.2


def open_socket(settings):
    """The bound UDP socket: (socket, SO_RXQ_OVFL set, receive buffer the kernel booked [bytes] (SO_RCVBUF)).

    Linux books twice the size asked for (half of it for its own overhead),
    and SO_RCVBUF reads back what it booked.

    Raises ValueError naming bind_address and port if it cannot listen there.
    """
    family = socket.AF_INET6 if ':' in settings.bind_address else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_DGRAM)
    try:
        if settings.receive_buffer:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, settings.receive_buffer)
        try:
            sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
            overflow_counted = True
        except OSError:
            overflow_counted = False  # not Linux: /proc alone, if there is one
        sock.bind((settings.bind_address, settings.port))
    except OSError as err:
        sock.close()
        raise ValueError(f'egm_bridge.bind_address={settings.bind_address}, egm_bridge.port={settings.port}: '
                         f'cannot listen there ({err.strerror})') from None
    sock.settimeout(SHUTDOWN_POLL_S)
    return sock, overflow_counted, sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)


class EgmBridgeNode(Node):
    """Receives EgmRobot datagrams, publishes JointState and diagnostics.

    Raises ValueError naming the parameter and its allowed values if a
    parameter is out of range or of the wrong type, or if the socket
    cannot be bound.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        # Set first so that destroy_node works on a node whose parameters were refused.
        self._stop = threading.Event()
        self._receiver = None
        self._socket = None
        values = declare_section(self, 'egm_bridge', EgmBridgeSettings, node_defaults('egm_bridge'))
        try:
            settings = EgmBridgeSettings(**values)
        except ValueError as err:
            raise ValueError(f'parameter {err}') from None
        self._joint_names = list(settings.joint_names)
        self._socket, self._overflow_counted, booked = open_socket(settings)
        self._inode = os.fstat(self._socket.fileno()).st_ino
        self._ipv6 = self._socket.family == socket.AF_INET6
        self._where = f'{settings.bind_address}:{settings.port}'
        self._hardware_id = f'IRC5 EGM {settings.allowed_sender or "any sender"} -> {self._where}'
        self._booked_buffer = booked

        self._input = EgmInput(settings, start_ns=self.get_clock().now().nanoseconds)
        self._joint_states = self.create_publisher(
            JointState, settings.topic, QoSProfile(depth=settings.qos_depth, reliability=ReliabilityPolicy.RELIABLE))
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # feed() runs on the socket thread, report() on the executor's.
        self._input_lock = threading.Lock()
        self.create_timer(settings.diagnostics_period, self._report)
        self._receiver = threading.Thread(target=self._receive, name='egm_receive', daemon=True)
        self._receiver.start()
        if settings.receive_buffer and booked < 2 * settings.receive_buffer:
            self.get_logger().warn(f'egm_bridge.receive_buffer={settings.receive_buffer}: the kernel granted '
                                   f'{booked // 2} bytes (net.core.rmem_max caps it)')
        self.get_logger().info(f'listening for EGM on {self._where}, publishing {settings.topic} '
                               f'({settings.stamping} stamps, receive buffer {booked} bytes booked)')

    def _receive(self):
        """Socket thread: receive, stamp, decode, count and publish each datagram."""
        clock = self.get_clock()
        ancillary = ANCILLARY_BYTES if self._overflow_counted else 0
        while not self._stop.is_set():
            try:
                data, ancdata, _, sender = self._socket.recvmsg(RECEIVE_BYTES, ancillary)
            except TimeoutError:
                continue
            except OSError:
                break
            receive_ns = clock.now().nanoseconds
            with self._input_lock:
                self._input.note_receive_buffer_drops(receive_buffer_drops(ancdata))
                result = self._input.feed(data, sender, receive_ns)
            if result is None:
                continue
            stamp_ns, sample = result
            try:
                self._joint_states.publish(joint_state_from_arrays(stamp_ns, self._joint_names, sample.q))
            except Exception:
                # A signal shuts the context down before main() can stop this
                # thread; publishing then fails, and that is no error.
                if self.context.ok():
                    raise
                break

    def _report(self):
        now_ns = self.get_clock().now().nanoseconds
        # The datagrams' counts arrive with the next datagram; /proc has them now.
        lost = proc_udp_drops(self._inode, self._ipv6)
        with self._input_lock:
            self._input.note_receive_buffer_drops(lost)
            level, message, values = self._input.report(now_ns)
        values = {'listen': self._where, 'receive_buffer_bytes': self._booked_buffer, **values}
        status = diagnostic_status(f'{self.get_fully_qualified_name()}: EGM input', level, message, values,
                                   hardware_id=self._hardware_id)
        self._diagnostics.publish(diagnostic_array(now_ns, [status]))
        if level != 'OK':
            self.get_logger().warn(f'{message} (last error: {values["last_error"] or "none"})',
                                   throttle_duration_sec=10.0)

    def destroy_node(self):
        """Stop the socket thread before the node's handles go away."""
        self._stop.set()
        if self._receiver is not None:
            self._receiver.join(timeout=2 * SHUTDOWN_POLL_S + 1.0)
        if self._socket is not None:
            self._socket.close()
        return super().destroy_node()


def main(args=None):
    """Console script ``irc5_egm_bridge``: run until Ctrl-C or shutdown; 2 if a parameter is refused."""
    return run_node(NODE_NAME, __doc__.split('\n\n')[0],
                    'Settings are ROS parameters egm_bridge.*: --ros-args -p egm_bridge.port:=6510 '
                    '(doc/egm_bridge.md).',
                    EgmBridgeNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
