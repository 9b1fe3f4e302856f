"""The pictures of doc/visualisation.md: the UD-7 replay through the live monitor, as the shipped layouts show it.

RViz, PlotJuggler and Foxglove do not run where this project is developed
(no Jazzy apt repository, no display), so this script draws what each
layout in ``layouts/`` shows, with matplotlib, from a bag of the monitor's
topics recorded while ``slip-monitor demo`` replays UD-7. It reads the
layouts themselves (the RViz displays and their topics and scales, the
PlotJuggler panels and curves, the Foxglove panels and message paths), so a
changed layout changes its picture. The pictures are our rendering, not
screenshots of the tools, and their captions say so.

    python doc/_scripts/render_views.py --out doc                  # record (about a minute), then draw
    python doc/_scripts/render_views.py --bag out/ud7_views --out doc   # draw from a bag recorded before

Run from the source tree with the project's venv (``.venv/bin/python``).
"""

import argparse
import json
import os
import random
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import yaml  # noqa: E402
from rosbags.rosbag2 import Reader, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LAYOUTS = ROOT / 'layouts'
URDF = ROOT / 'urdf' / 'irb140_pg70.urdf'
# slip-monitor demo runs its nodes in this namespace; the layouts name the topics without it.
DEMO_NAMESPACE = '/slip_demo'
TOPICS = {
    '/slip_monitor/state': 'sensor_msgs/msg/JointState',
    '/slip_monitor/grip_advice': 'sensor_msgs/msg/JointState',
    '/slip_monitor/markers': 'visualization_msgs/msg/MarkerArray',
    '/slip_monitor/contact_1/wrench': 'geometry_msgs/msg/WrenchStamped',
    '/slip_monitor/contact_2/wrench': 'geometry_msgs/msg/WrenchStamped',
    '/slip_monitor/slip': 'std_msgs/msg/Bool',
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# A fresh DDS domain for the recording, so nothing else on the machine is heard (ROS_DOMAIN_ID 0-232).
DOMAIN_RANGE = (150, 230)
SPIN_STEP = 0.05        # s
DRAIN_TIME = 1.0        # s of listening after the demo ends
CAPTION = 'our rendering (matplotlib) of what {tool} shows with layouts/{layout}, from a bag of the UD-7 replay; ' \
          'not a screenshot of {tool}'
# The close-up's half width around the contacts [m].
CLOSE_UP = 0.04
LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def record(bag_path):
    """Run ``slip-monitor demo`` and write every topic of TOPICS it produces to a new mcap bag."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    from visualization_msgs.msg import MarkerArray

    from slip_monitor.commands.processes import localhost_discovery
    from slip_monitor.share import executable

    classes = {'sensor_msgs/msg/JointState': JointState, 'visualization_msgs/msg/MarkerArray': MarkerArray,
               'geometry_msgs/msg/WrenchStamped': WrenchStamped, 'std_msgs/msg/Bool': Bool,
               'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray}
    localhost_discovery()
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(*DOMAIN_RANGE)))
    rclpy.init(args=[])
    node = Node('view_recorder')
    received = []
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    for topic, type_name in TOPICS.items():
        name = topic if topic == '/diagnostics' else DEMO_NAMESPACE + topic
        node.create_subscription(classes[type_name], name,
                                 lambda data, topic=topic: received.append((topic, time.time_ns(), data)), qos,
                                 raw=True)
    demo = subprocess.Popen([executable('slip-monitor'), 'demo', '--plot', str(Path(bag_path).with_suffix('.png'))])
    try:
        while demo.poll() is None:
            rclpy.spin_once(node, timeout_sec=SPIN_STEP)
        end = time.monotonic() + DRAIN_TIME
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=SPIN_STEP)
    finally:
        if demo.poll() is None:
            demo.terminate()
        node.destroy_node()
        rclpy.try_shutdown()
    if demo.returncode != 0:
        raise SystemExit(f'slip-monitor demo exited {demo.returncode}')
    with Writer(Path(bag_path), version=8) as writer:
        connections = {topic: writer.add_connection(topic, type_name, typestore=TYPESTORE)
                       for topic, type_name in TOPICS.items()}
        for topic, stamp_ns, data in received:
            writer.write(connections[topic], stamp_ns, data)
    print(f'recorded {len(received)} messages into {bag_path}')


def read_bag(bag_path):
    """{topic: [message]} of a bag written by :func:`record`, in arrival order."""
    messages = {topic: [] for topic in TOPICS}
    with Reader(Path(bag_path)) as reader:
        for connection, _, data in reader.messages():
            messages[connection.topic].append(TYPESTORE.deserialize_cdr(data, connection.msgtype))
    return messages


def stamp_s(msg):
    """The header stamp of a message [s] (a MarkerArray's: its first marker's)."""
    header = msg.markers[0].header if hasattr(msg, 'markers') else msg.header
    return header.stamp.sec + header.stamp.nanosec * 1e-9


class Series:
    """The recorded time series that the layouts' curves and message paths name."""

    def __init__(self, messages, time_zero):
        self.messages = messages
        self.time_zero = time_zero

    def joint(self, topic, name, field):
        """(t, values) of one joint's position or effort in a JointState topic (PlotJuggler's /topic/name/field)."""
        t, values = [], []
        for msg in self.messages[topic]:
            names = list(msg.name)
            if name in names and len(getattr(msg, field)) > names.index(name):
                t.append(stamp_s(msg) - self.time_zero)
                values.append(getattr(msg, field)[names.index(name)])
        return np.array(t), np.array(values)

    def index(self, topic, field, i):
        """(t, values) of element i of a JointState array field (Foxglove's /topic.field[i])."""
        msgs = [msg for msg in self.messages[topic] if len(getattr(msg, field)) > i]
        return (np.array([stamp_s(msg) - self.time_zero for msg in msgs]),
                np.array([getattr(msg, field)[i] for msg in msgs]))

    def plotjuggler(self, curve):
        """(t, values, label) of a PlotJuggler curve name such as /slip_monitor/state/friction_use_1/position."""
        topic, name, field = curve.rsplit('/', 2)
        t, values = self.joint(topic, name, field)
        return t, values, f'{name}/{field}'

    def foxglove(self, path):
        """(t, values) of a Foxglove message path such as /slip_monitor/state.position[1]."""
        match = re.fullmatch(r'(/[\w/]+)\.(\w+)\[(\d+)\]', path)
        if not match:
            raise ValueError(f'message path {path!r}; expected /topic.field[index]')
        return self.index(match[1], match[2], int(match[3]))


def robot_frames(joint_state):
    """{frame name: (R (3, 3), p (3,))} of the URDF's links in base_link at a JointState of the replay.

    The replay names the arm joints and the finger gap (gripper_finger_gap);
    each finger joint of the URDF is half of it, as robot_state_publisher
    would need them.
    """
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    values = dict(zip(joint_state.name, joint_state.position))
    gap = values.get('gripper_finger_gap', 0.0)
    q = pin.neutral(model)
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        q[model.joints[joint_id].idx_q] = gap / 2 if name.startswith('finger_joint') else values.get(name, 0.0)
    pin.framesForwardKinematics(model, data, q)
    frames = {}
    for frame_id, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.BODY:
            placement = data.oMf[frame_id]
            frames[frame.name] = (np.array(placement.rotation), np.array(placement.translation))
    return frames


def quat_to_rot(w, x, y, z):
    """Rotation matrix (3, 3) of a unit quaternion."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def nearest(msgs, t):
    """The message whose header stamp is nearest to t [s of ROS time]."""
    return min(msgs, key=lambda msg: abs(stamp_s(msg) - t))


def rviz_displays():
    """The enabled displays of the RViz config: [(class name, settings)]."""
    config = yaml.safe_load((LAYOUTS / 'slip_monitor.rviz').read_text())
    return [(display['Class'].split('/')[-1], display) for display in config['Visualization Manager']['Displays']
            if display.get('Enabled', True)]


def draw_scene(ax, messages, t, half_width=None, shown=None):
    """The RViz config's displays at ROS time t on a matplotlib 3D axis.

    half_width: a close-up of the contacts [m]; shown: the topics a panel shows
    (a Foxglove 3D panel's), else every display of the RViz config.
    """
    frames = robot_frames(nearest(messages['/joint_states'], t))
    markers = nearest(messages['/slip_monitor/markers'], t).markers
    centre = np.mean([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                      for m in markers if m.ns == 'friction_ellipsoid'], axis=0)
    for kind, display in rviz_displays():
        if shown is not None and not {_display_topic(display), kind} & shown:
            continue
        if kind == 'RobotModel':
            chain = ['base_link'] + [f'link_{i}' for i in range(1, 7)]
            if half_width is None:
                ax.plot(*np.array([frames[name][1] for name in chain]).T, color='0.45', linewidth=4,
                        solid_capstyle='round')
            for finger in ('finger_1', 'finger_2'):
                tip, root = frames[finger][1], frames['link_6'][1]
                if half_width is not None:  # matplotlib does not clip 3D lines: stop the finger at the box
                    root = tip + (root - tip) * min(1.0, half_width / np.linalg.norm(root - tip))
                ax.plot(*np.array([root, tip]).T, color='0.45', linewidth=3)
        elif kind == 'TF':
            size = float(display.get('Marker Scale', 1.0)) * (0.05 if half_width is None else 0.03)
            names = ('base_link', 'link_6', 'finger_1', 'finger_2') if half_width is None else ('finger_1', 'finger_2')
            for name in names:
                R, p = frames[name]
                for axis, color in zip(R.T, ('r', 'g', 'b')):
                    ax.plot(*np.array([p, p + size * axis]).T, color=color, linewidth=1.5)
                if display.get('Show Names', False):
                    ax.text(*p, f' {name}', fontsize=7, color='0.2')
        elif kind == 'MarkerArray':
            for marker in nearest(messages[display['Topic']['Value']], t).markers:
                color = (marker.color.r, marker.color.g, marker.color.b, marker.color.a)
                if marker.ns == 'friction_ellipsoid':
                    _ellipsoid(ax, marker, color)
                else:
                    tail, tip = (np.array([p.x, p.y, p.z]) for p in marker.points)
                    ax.plot(*np.array([tail, tip]).T, color=color[:3], linewidth=2.5)
        elif kind == 'Wrench':
            wrench = nearest(messages[display['Topic']['Value']], t)
            R, p = frames[wrench.header.frame_id]
            force = R @ np.array([wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z])
            scale = float(display.get('Force Arrow Scale', 1.0))
            rgb = [int(v) / 255 for v in display.get('Force Color', '204; 41; 204').split(';')]
            ax.quiver(*p, *(force * scale), color=rgb, linewidth=1.5, arrow_length_ratio=0.2)
    if half_width is not None:
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
            setter(c - half_width, c + half_width)
    else:
        ax.set_xlim(-0.2, 0.8)
        ax.set_ylim(-0.5, 0.5)
        ax.set_zlim(0.0, 1.0)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel('x [m]', fontsize=7)
    ax.set_ylabel('y [m]', fontsize=7)
    ax.set_zlabel('z [m]', fontsize=7)
    ax.tick_params(labelsize=6)
    ax.view_init(elev=20, azim=35)


def _display_topic(display):
    """The topic an RViz display reads (RobotModel: its description topic), or None."""
    topic = display.get('Topic') or display.get('Description Topic') or {}
    return topic.get('Value')


def _ellipsoid(ax, marker, color):
    """An RViz SPHERE marker: scale is the full size along its own axes."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    unit = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    half = np.array([marker.scale.x, marker.scale.y, marker.scale.z]) / 2
    o = marker.pose.orientation
    R = quat_to_rot(o.w, o.x, o.y, o.z)
    p = np.array([marker.pose.position.x, marker.pose.position.y, marker.pose.position.z])
    surface = (unit * half) @ R.T + p
    ax.plot_surface(surface[..., 0], surface[..., 1], surface[..., 2], color=color[:3], alpha=color[3],
                    linewidth=0)


def worst_instant(series, messages):
    """ROS time [s] of the largest friction use in the replay (where the pictures look)."""
    state = messages['/slip_monitor/state']
    names = list(state[0].name)
    peaks = [max(msg.position[names.index('friction_use_1')], msg.position[names.index('friction_use_2')])
             for msg in state]
    finite = [(q if np.isfinite(q) else -1.0) for q in peaks]
    return stamp_s(state[int(np.argmax(finite))])


def render_rviz(messages, t, out):
    fig = plt.figure(figsize=(11, 5.2))
    for position, half_width, title in ((1, None, 'the arm, base_link'), (2, CLOSE_UP, 'close-up of the contacts')):
        ax = fig.add_subplot(1, 2, position, projection='3d')
        draw_scene(ax, messages, t, half_width)
        ax.set_title(title, fontsize=9)
    fig.suptitle('RViz: robot model, TF, friction ellipsoids and tangential forces (~/markers), contact wrenches\n'
                 + CAPTION.format(tool='RViz', layout='slip_monitor.rviz'), fontsize=8)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def render_plotjuggler(series, t_mark, out):
    root = ET.parse(LAYOUTS / 'slip_monitor.plotjuggler.xml').getroot()
    areas = root.findall('.//DockArea')
    fig, axes = plt.subplots(len(areas), 1, figsize=(10, 2.0 * len(areas)), sharex=True)
    for ax, area in zip(axes, areas):
        plot = area.find('plot')
        for curve in plot.findall('curve'):
            t, values, label = series.plotjuggler(curve.get('name'))
            drawstyle = 'steps-post' if plot.get('style') == 'Steps' else 'default'
            ax.plot(t, values, color=curve.get('color'), label=label, linewidth=1.0, drawstyle=drawstyle)
        limits = plot.find('range')
        ax.set_ylim(float(limits.get('bottom')), float(limits.get('top')))
        ax.set_title(area.get('name'), fontsize=8, loc='left')
        ax.axvline(t_mark, color='0.6', linewidth=0.8, linestyle=':')
        ax.legend(fontsize=7, loc='upper left')
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel('log time [s] (header stamps)', fontsize=8)
    fig.suptitle(CAPTION.format(tool='PlotJuggler', layout='slip_monitor.plotjuggler.xml'), fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def render_foxglove(messages, series, t_mark, out):
    layout = json.loads((LAYOUTS / 'slip_monitor.foxglove.json').read_text())
    panels = layout['configById']
    plots = [name for name in panels if name.startswith('Plot!')]
    fig = plt.figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(len(plots) + 1, 2, width_ratios=(1, 1.2))
    for name, panel in panels.items():
        kind = name.split('!')[0]
        if kind == '3D':
            ax = fig.add_subplot(grid[:-1, 0], projection='3d')
            draw_scene(ax, messages, t_mark + series.time_zero, CLOSE_UP, set(panel['topics']) | {'TF'})
            ax.set_title(f'{name}: {", ".join(panel["topics"])}, TF', fontsize=8)
        elif kind == 'Indicator':
            ax = fig.add_subplot(grid[-1, 0])
            slipping = bool(nearest_bool(messages, panel['path'], t_mark + series.time_zero))
            rule = next((r for r in panel['rules'] if r['rawValue'] == str(slipping).lower()), None)
            color, label = (rule['color'], rule['label']) if rule else (panel['fallbackColor'], panel['fallbackLabel'])
            ax.set_facecolor(color)
            ax.text(0.5, 0.5, label, ha='center', va='center', fontsize=16, color='white', transform=ax.transAxes)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f'{name}: {panel["path"]}', fontsize=8)
        elif kind == 'DiagnosticSummary':
            ax = fig.add_subplot(grid[-1, 1])
            ax.axis('off')
            report = nearest(messages[panel['topicToRender']], t_mark + series.time_zero)
            lines = [f'{LEVEL_NAMES.get(int(s.level), "?")}  {s.name}: {s.message}' for s in report.status]
            ax.text(0, 1, '\n'.join(lines[:6]), va='top', fontsize=7, family='monospace', transform=ax.transAxes)
            ax.set_title(f'{name}: {panel["topicToRender"]} (the report nearest the 3D view\'s time)', fontsize=8,
                         loc='left')
    for row, name in enumerate(plots):
        panel = panels[name]
        ax = fig.add_subplot(grid[row, 1])
        for path in panel['paths']:
            t, values = series.foxglove(path['value'])
            ax.plot(t, values, label=path.get('label', path['value']), linewidth=1.0)
        if 'minYValue' in panel or 'maxYValue' in panel:
            ax.set_ylim(panel.get('minYValue'), panel.get('maxYValue'))
        ax.axvline(t_mark, color='0.6', linewidth=0.8, linestyle=':')
        ax.set_title(f'{name}: {panel.get("title", "")}', fontsize=8, loc='left')
        ax.legend(fontsize=7, loc='upper left')
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(CAPTION.format(tool='Foxglove', layout='slip_monitor.foxglove.json'), fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def nearest_bool(messages, path, t):
    """The value of a Bool topic's .data nearest (in arrival order, by ~/state's stamps) to ROS time t."""
    topic = path.rsplit('.', 1)[0]
    flags = messages[topic]
    state = messages['/slip_monitor/state']
    # Bool has no stamp: ~/slip goes out with every ~/state, one for one, so the k-th of each belong together.
    k = min(range(min(len(flags), len(state))), key=lambda i: abs(stamp_s(state[i]) - t))
    return flags[k].data


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--bag', type=Path, help='draw from this bag instead of recording one')
    parser.add_argument('--out', type=Path, default=ROOT / 'doc', help='folder for the PNGs (default doc/)')
    args = parser.parse_args(argv)
    bag = args.bag
    if bag is None:
        bag = ROOT / 'out' / f'ud7_views_{time.strftime("%Y%m%d_%H%M%S")}'
        bag.parent.mkdir(exist_ok=True)
        record(bag)
    messages = read_bag(bag)
    missing = [topic for topic, msgs in messages.items() if not msgs]
    if missing:
        raise SystemExit(f'{bag}: nothing recorded on {", ".join(missing)}')
    from slip_monitor.settings import node_defaults
    series = Series(messages, node_defaults('replay')['clock_start'])
    t = worst_instant(series, messages)
    args.out.mkdir(parents=True, exist_ok=True)
    render_rviz(messages, t, args.out / 'view_rviz_ud7.png')
    render_plotjuggler(series, t - series.time_zero, args.out / 'view_plotjuggler_ud7.png')
    render_foxglove(messages, series, t - series.time_zero, args.out / 'view_foxglove_ud7.png')
    print(f'wrote view_rviz_ud7.png, view_plotjuggler_ud7.png, view_foxglove_ud7.png to {args.out} '
          f'(the 3D views at log time {t - series.time_zero:.3f} s, the largest Q_i)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
