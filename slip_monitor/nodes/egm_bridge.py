"""The ``irc5_egm_bridge`` node: EGM datagrams from an ABB IRC5 in, JointState out.

Passive: it only listens. A thread of its own blocks on the UDP socket,
stamps, decodes, counts and publishes each datagram (all bookkeeping is
:class:`msg_bridge.egm.EgmInput`), so spinning never waits on the network.
The executor keeps the diagnostics timer and parameter services. Handing
each datagram to the executor instead (a guard condition per datagram)
cost about 0.2 ms of CPU per wake-up in rclpy's Python executor, nearly a
fifth of a core at 250 Hz; rclpy publishers may be used from any thread.

Publishes ``joint_states`` (sensor_msgs/JointState, rad) and ``/diagnostics``
(one status: counts received / published / dropped by reason, sequence gaps
and reorders, input rate, clock offset).

    irc5_egm_bridge --ros-args -p bind_address:=0.0.0.0 -p allowed_sender:=192.168.125.1
"""

import socket
import sys
import threading

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from msg_bridge.diagnostics import diagnostic_array, diagnostic_status
from msg_bridge.egm import STAMPING_MODES, EgmInput, EgmInputParams, parse_address
from msg_bridge.joint_state import joint_state_from_arrays
from slip_monitor.nodes.run import run_node

NODE_NAME = 'irc5_egm_bridge'
DEFAULT_JOINT_NAMES = [f'joint_{i}' for i in range(1, 7)]
# An EgmRobot datagram is a few hundred bytes; the largest UDP payload fits anyway.
RECEIVE_BYTES = 65535
# How often the receive thread looks up from the socket to see whether the
# node is being destroyed.
SHUTDOWN_POLL_S = 0.2


def _integer(lo, hi):
    return {'type': ParameterType.PARAMETER_INTEGER,
            'integer_range': [IntegerRange(from_value=lo, to_value=hi, step=1)]}


def _double(lo, hi):
    return {'type': ParameterType.PARAMETER_DOUBLE,
            'floating_point_range': [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]}


def _string(constraints=''):
    return {'type': ParameterType.PARAMETER_STRING, 'additional_constraints': constraints}


# name: (default, description, descriptor fields); also the order of declaration.
PARAMETERS = {
    'bind_address': ('127.0.0.1', 'local address to listen on; 0.0.0.0 listens on every interface',
                     _string('an IP address')),
    'port': (6510, 'UDP port the controller sends to (its UdpUc remote port)', _integer(1, 65535)),
    'allowed_sender': ('', "the controller's address; datagrams from any other are dropped; '' accepts all",
                       _string("an IP address or ''")),
    'joint_names': (DEFAULT_JOINT_NAMES, 'JointState names of feedBack.joints, in order',
                    {'type': ParameterType.PARAMETER_STRING_ARRAY,
                     'additional_constraints': 'expected_joints distinct names'}),
    'expected_joints': (6, 'joints per datagram; others are dropped as wrong_joint_count', _integer(1, 64)),
    'stamping': ('robot_clock', 'robot_clock: controller time mapped onto ROS time; receive_time: arrival time',
                 _string(' or '.join(STAMPING_MODES))),
    'topic': ('joint_states', 'JointState topic', _string('a topic name')),
    'diagnostics_period': (1.0, 'seconds between /diagnostics reports', _double(0.1, 60.0)),
    'clock_window': (2.0, 'seconds of robot time the clock-offset minimum filter looks back',
                     _double(0.1, 60.0)),
}


def _allowed(descriptor):
    if descriptor.integer_range:
        r = descriptor.integer_range[0]
        return f'{r.from_value} <= {descriptor.name} <= {r.to_value} (integer)'
    if descriptor.floating_point_range:
        r = descriptor.floating_point_range[0]
        return f'{r.from_value:g} <= {descriptor.name} <= {r.to_value:g}'
    return descriptor.additional_constraints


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
        values = {name: self._declare(name, *spec) for name, spec in PARAMETERS.items()}
        bind_address = parse_address('bind_address', values['bind_address'])
        self._joint_names = list(values['joint_names'])
        if len(self._joint_names) != values['expected_joints'] or len(set(self._joint_names)) != len(self._joint_names):
            raise ValueError(f'joint_names={self._joint_names}; expected {values["expected_joints"]} distinct '
                             f'names (expected_joints={values["expected_joints"]})')
        if not values['topic']:
            raise ValueError("topic=''; expected a topic name such as joint_states")
        params = EgmInputParams(expected_joints=values['expected_joints'], allowed_sender=values['allowed_sender'],
                                stamping=values['stamping'], clock_window_s=values['clock_window'])

        family = socket.AF_INET6 if ':' in bind_address else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._socket.bind((bind_address, values['port']))
        except OSError as err:
            self._socket.close()
            self._socket = None
            raise ValueError(f'bind_address={bind_address}, port={values["port"]}: cannot listen there '
                             f'({err.strerror})') from None
        self._socket.settimeout(SHUTDOWN_POLL_S)
        self._where = f'{bind_address}:{values["port"]}'
        self._hardware_id = f'IRC5 EGM {params.allowed_sender or "any sender"} -> {self._where}'

        self._input = EgmInput(params, start_ns=self.get_clock().now().nanoseconds)
        self._joint_states = self.create_publisher(JointState, values['topic'], 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # feed() runs on the socket thread, report() on the executor's.
        self._input_lock = threading.Lock()
        self.create_timer(values['diagnostics_period'], self._report)
        self._receiver = threading.Thread(target=self._receive, name='egm_receive', daemon=True)
        self._receiver.start()
        self.get_logger().info(f'listening for EGM on {self._where}, publishing {values["topic"]} '
                               f'({params.stamping} stamps)')

    def _declare(self, name, default, description, descriptor_fields):
        descriptor = ParameterDescriptor(name=name, description=description, read_only=True, **descriptor_fields)
        try:
            return self.declare_parameter(name, default, descriptor).value
        except ParameterException as err:
            raise ValueError(f'parameter {name}: {err}; expected {_allowed(descriptor)}') from None

    def _receive(self):
        """Socket thread: receive, stamp, decode, count and publish each datagram."""
        clock = self.get_clock()
        while not self._stop.is_set():
            try:
                data, sender = self._socket.recvfrom(RECEIVE_BYTES)
            except TimeoutError:
                continue
            except OSError:
                break
            receive_ns = clock.now().nanoseconds
            with self._input_lock:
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
        with self._input_lock:
            level, message, values = self._input.report(now_ns)
        status = diagnostic_status(f'{NODE_NAME}: EGM input', level, message,
                                   {'listen': self._where, **values}, hardware_id=self._hardware_id)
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
                    'Everything else is a ROS parameter: --ros-args -p NAME:=VALUE (README "IRC5 EGM bridge").',
                    EgmBridgeNode, args=args)


if __name__ == '__main__':
    sys.exit(main())
