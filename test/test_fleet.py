"""``slip-monitor fleet``: a made SYNTHETIC fleet on Dask equals ``analyze`` per log, survives kills, runs on a cluster.

The fleet is small (made here with make-fleet, plus a CSV log and a bag over
the sample limit) so the three Dask runs stay within seconds each. Each run's
tables are checked against ``slip-monitor analyze --json`` of every log, and
the held bags against the static load worked by hand; broken files must be
rows with their errors. Processes started here (the killed run, the Dask
scheduler and worker) listen on 127.0.0.1 only, are waited for with deadlines,
and are killed by their process group on every path.
"""

import json
import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from slip_monitor.cli import main as cli_main
from slip_monitor.experiments.synthetic import UpDownMotion, updown_chirp
from slip_monitor.fleet.discover import discover_logs
from slip_monitor.fleet.job import FleetJob, run_fleet
from slip_monitor.fleet.make import make_fleet
from slip_monitor.fleet.parts import EVENTS, LOGS, part_folder, table_path
from slip_monitor.fleet.settings import FleetSettings
from slip_monitor.logs.bag import read_custom_data, write_joint_bag
from slip_monitor.logs.joint_log import write_joint_log
from slip_monitor.logs.motion_log import BAG_GRIPPER_JOINT, BAG_JOINT_NAMES
from slip_monitor.model.params import default_params_path
from slip_monitor.model import load_params
from slip_monitor.report.log_analysis import LogOptions, analyze_file
from slip_monitor.share import executable, share_path

BIN = Path(sys.executable).parent
# Above the made bags' 500 messages and 2001 model points (2 s at 250 Hz, 1 ms steps), below the big bag's.
MAX_SAMPLES = 5000
BIG_MESSAGES = 6000
# A still, level grasp at q7 = 45.70 mm (test_offline_analysis.py): each finger carries m g / 2 =
# 0.0802 * 9.81 / 2 = 0.39338 N tangentially against mu F_ob = 0.373 * 3.5587 = 1.32740 N, so
# Q_i = (0.39338 / 1.32740)^2 = 0.08783 (3.22) at both contacts.
HOLD_GAP = 0.0457
HOLD_Q = 0.08783
# The broken files and what their rows must say.
EXPECTED_ERRORS = {'truncated': 'not a readable rosbag2 bag', 'empty': 'not a readable rosbag2 bag',
                   'corrupt': '', 'no-jointstate': "no topic '/joint_states'", 'big': 'more than the limit'}
# Bounded waits [s] for the processes started here.
START_TIMEOUT = 60
RUN_TIMEOUT = 120


@pytest.fixture(scope='module')
def fleet(tmp_path_factory):
    """{path: kind} of a made fleet of 9 bags (4 broken) plus a CSV log and a bag over MAX_SAMPLES."""
    root = tmp_path_factory.mktemp('fleet')
    kinds = {str(m.path.resolve()): m.kind for m in make_fleet(root / 'bags', 9, duration=2.0, broken=4, seed=0)}
    t, q = updown_chirp(UpDownMotion(rest_before=0.3, oscillation=1.4, rest_after=0.3, ramp=0.2, f_end=3.0))
    (root / 'csv').mkdir()
    write_joint_log(root / 'csv' / 'updown_SYNTHETIC.csv', t, q,
                    meta={'source': 'SYNTHETIC', 'robot': 'csv-robot', 'cell': 'cell-c',
                          'start_time': '2026-12-03T10:00:00+00:00'})
    kinds[str((root / 'csv' / 'updown_SYNTHETIC.csv').resolve())] = 'csv'
    big = root / 'bags' / 'big_SYNTHETIC'
    write_joint_bag(big, np.arange(BIG_MESSAGES) * 4_000_000, list(BAG_JOINT_NAMES) + [BAG_GRIPPER_JOINT],
                    np.zeros((BIG_MESSAGES, 7)) + HOLD_GAP, meta={'source': 'SYNTHETIC', 'robot': 'big'})
    kinds[str(big.resolve())] = 'big'
    return root, kinds


@pytest.fixture(scope='module')
def analyzed(fleet, tmp_path_factory):
    """{path: slip-monitor analyze --json document} of every good log, through the command line's own main."""
    root, kinds = fleet
    folder = tmp_path_factory.mktemp('analyze')
    documents = {}
    for k, (path, kind) in enumerate(kinds.items()):
        if kind in EXPECTED_ERRORS:
            continue
        out = folder / f'{k}.json'
        # A made bag names its preset in its metadata, as the fleet reads it; analyze is told it.
        preset = read_custom_data(path).get('params') if kind != 'csv' else None
        params = ['--params', str(share_path('config', preset))] if preset else []
        assert cli_main(['analyze', path, '--json', str(out), *params]) == 0
        documents[path] = json.loads(out.read_text())
    return documents


def _job(out, logs_per_task=1):
    return FleetJob(out=str(out), params=str(default_params_path()), options=LogOptions(max_samples=MAX_SAMPLES),
                    observations=None,
                    settings=replace(FleetSettings.defaults(), max_samples=MAX_SAMPLES, logs_per_task=logs_per_task))


def _check_tables(out, fleet, analyzed):
    """The tables in out hold one row per log of the fleet, equal to analyze's, and the errors named."""
    root, kinds = fleet
    logs = pq.read_table(table_path(out, LOGS)).to_pylist()
    events = pq.read_table(table_path(out, EVENTS)).to_pylist()
    assert sorted(row['path'] for row in logs) == sorted(kinds)
    assert len({row['log_id'] for row in logs}) == len(kinds)
    for row in logs:
        kind = kinds[row['path']]
        if kind in EXPECTED_ERRORS:
            assert row['status'] == 'error' and EXPECTED_ERRORS[kind] in row['error'], row
            continue
        assert row['status'] == 'ok', row
        document = analyzed[row['path']]
        quality = np.array(document['result']['quality_contacts'], dtype=float)
        assert (row['peak_q1'], row['peak_q2']) == tuple(np.max(quality, axis=0))
        assert row['model_points'] == len(quality)
        regions = [(r['contact'], r['start'], r['end'], r['peak_quality']) for r in document['result']['regions']]
        mine = sorted((e['contact'], e['start_s'], e['end_s'], e['peak_quality']) for e in events
                      if e['log_id'] == row['log_id'])
        assert mine == sorted(regions)
        assert row['slip_regions'] == len(regions) and row['first_slip_s'] == document['first_slip_s']
        if kind != 'csv':
            info = yaml.safe_load((Path(row['path']) / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
            assert row['robot'] == info['custom_data']['robot'] and row['samples'] == info['message_count']
        if kind == 'hold' and f'finger_gap={HOLD_GAP:g}' in document['meta']['settings']:
            assert (row['peak_q1'], row['peak_q2']) == pytest.approx((HOLD_Q, HOLD_Q), abs=2e-5)
    assert {kinds[row['path']] for row in logs if row['slip_regions']}, 'the made fleet should hold a slipping log'
    assert [row for row in logs if kinds[row['path']] == 'csv'][0]['robot'] == 'csv-robot'
    return logs


@contextmanager
def _started(*argv, **kwargs):
    """A process of ours in its own process group, killed with the group when the block ends."""
    process = subprocess.Popen(argv, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               **kwargs)
    try:
        yield process
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait(timeout=START_TIMEOUT)


def _wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        time.sleep(0.01)


def _children(pid):
    """Process ids whose parent is pid (from /proc)."""
    found = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _parts(out):
    return sorted(part_folder(out, LOGS).glob('*.parquet'))


def _stored_ids(out):
    """[[log ids] of each logs part under out]."""
    return [pq.read_table(path, columns=['log_id'])['log_id'].to_pylist() for path in _parts(out)]


def _fleet_argv(root, out, *extra):
    return [executable('slip-monitor'), 'fleet', str(root), '--out', str(out), '--max-samples', str(MAX_SAMPLES),
            '--no-progress', *extra]


@contextmanager
def _dask_cluster(folder):
    """The address of a dask scheduler and one worker (one thread) started here on 127.0.0.1."""
    scheduler_file = folder / 'scheduler.json'
    with _started(str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1', '--port', '0', '--no-dashboard',
                  '--scheduler-file', str(scheduler_file)):
        _wait_for(lambda: scheduler_file.exists() and 'address' in (scheduler_file.read_text() or '{}'),
                  START_TIMEOUT, 'the dask scheduler')
        address = json.loads(scheduler_file.read_text())['address']
        assert address.startswith('tcp://127.0.0.1:')
        with _started(str(BIN / 'dask'), 'worker', address, '--nworkers', '1', '--nthreads', '1', '--host',
                      '127.0.0.1', '--no-dashboard', '--local-directory', str(folder / 'worker')):
            yield address


def _check_report(out, logs, capsys):
    """fleet-report: its top log and slip events per robot as the rows say, and a PNG."""
    capsys.readouterr()
    assert cli_main(['fleet-report', str(out), '--top', '1']) == 0
    top = max((row for row in logs if row['status'] == 'ok'), key=lambda row: row['peak_q'])
    lines = capsys.readouterr().out.splitlines()
    assert Path(top['path']).name in lines[2] and f"{top['peak_q']:.3f}" in lines[2]
    events_of = {}
    for row in logs:
        robot = row['robot'] or '(none)'
        events_of[robot] = events_of.get(robot, 0) + (row['slip_regions'] or 0)
    for robot, count in events_of.items():
        assert any(line.split()[:1] == [robot] and line.split()[4] == str(count) for line in lines), robot
    assert (out / 'fleet_report.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_a_killed_local_run_resumed_on_a_dask_cluster_ends_with_one_row_per_log(fleet, analyzed, tmp_path, capsys):
    # The LocalCluster run (one worker, two logs a task) is killed part-way: its worker, then the client
    # before the worker's nanny has brought it back. --resume then runs on a dask scheduler + worker
    # started here, three logs a task.
    root, kinds = fleet
    out = tmp_path / 'out'
    with _dask_cluster(tmp_path) as address:
        with _started(*_fleet_argv(root, out, '--workers', '1', '--logs-per-task', '2')) as client:
            _wait_for(lambda: len(_parts(out)) >= 1, RUN_TIMEOUT, 'a finished task')
            workers = [pid for pid in _children(client.pid)
                       if b'spawn_main' in Path(f'/proc/{pid}/cmdline').read_bytes()]
            assert len(workers) == 1, 'the LocalCluster should run its worker as a process'
            os.kill(workers[0], signal.SIGKILL)
            client.send_signal(signal.SIGKILL)
            client.wait(timeout=START_TIMEOUT)
        parts = {path.stem: path.stat().st_mtime_ns for path in _parts(out)}
        stored = _stored_ids(out)
        assert max(map(len, stored)) == 2 and min(map(len, stored)) >= 1, 'a task stores its logs together'
        done = {log_id for ids in stored for log_id in ids}
        assert 0 < len(done) < len(kinds), 'the run should have been killed part-way'
        for path in _parts(out) + sorted(part_folder(out, EVENTS).glob('*.parquet')):
            pq.read_table(path)  # every part file is a whole Parquet file
        assert not table_path(out, LOGS).exists()

        summary = run_fleet([root], _job(out, logs_per_task=3), scheduler=address, resume=True, progress=False)
    assert (summary.found, summary.skipped, summary.analysed) == (len(kinds), len(done), len(kinds) - len(done))
    assert summary.log_rows == len(kinds)
    stored_once = sorted(log_id for ids in _stored_ids(out) for log_id in ids)
    assert stored_once == sorted(log.log_id for log in discover_logs([root])), 'every log in one part, once'
    assert {path.stem: path.stat().st_mtime_ns for path in _parts(out) if path.stem in parts} == parts
    logs = _check_tables(out, fleet, analyzed)
    assert not list(part_folder(out, LOGS).glob('.*'))
    # Rows of the killed run stay as they were; the rest came from the cluster's worker.
    assert {row['worker'] for row in logs if row['log_id'] in done}.isdisjoint(
        {row['worker'] for row in logs if row['log_id'] not in done})
    _check_report(out, logs, capsys)


def test_discovery_takes_bag_folders_whole_and_each_log_once(fleet):
    root, kinds = fleet
    found = discover_logs([root, root / 'bags', root / 'csv' / 'updown_SYNTHETIC.csv'])
    assert sorted(log.path for log in found) == sorted(kinds)
    assert {log.kind for log in found} == {'bag', 'csv'}


def test_a_second_run_into_the_same_folder_needs_resume(fleet, tmp_path):
    root, _ = fleet
    (part_folder(tmp_path, LOGS)).mkdir(parents=True)
    (part_folder(tmp_path, LOGS) / 'x.parquet').write_bytes(b'')
    with pytest.raises(ValueError, match='--resume'):
        run_fleet([root], _job(tmp_path), workers=1, progress=False)


def _joint_state_bag(path, names_of, positions_of, velocity=True):
    """A bag of 20 JointState messages; names_of(k), positions_of(k) give message k's names and positions."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore
    typestore = get_typestore(Stores.ROS2_JAZZY)
    types = typestore.types
    with Writer(path, version=9) as writer:
        connection = writer.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=typestore)
        for k in range(20):
            names, position = names_of(k), np.asarray(positions_of(k), dtype=float)
            stamp = types['builtin_interfaces/msg/Time'](sec=100 + k, nanosec=7 * k)
            msg = types['sensor_msgs/msg/JointState'](
                header=types['std_msgs/msg/Header'](stamp=stamp, frame_id='base'), name=names, position=position,
                velocity=position * 2 if velocity else np.empty(0), effort=np.empty(0))
            writer.write(connection, k, typestore.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))
    return path


@pytest.mark.parametrize('case', ['reordered with extras', 'names change', 'nan in record 5'])
def test_bag_positions_are_read_as_written_whatever_the_layout(tmp_path, case):
    # Names in another order plus an extra joint, every message alike: read in one numpy pass; a name
    # that grows from message 10 on: read message by message; a NaN: the error names record 5.
    from slip_monitor.logs.bag import BagFormatError, read_joint_bag
    wanted = [f'joint_{i}' for i in range(1, 7)]
    order = ['joint_3', 'extra', 'joint_1', 'joint_2', 'joint_6', 'joint_5', 'joint_4']
    longer = ['joint_3', 'extra_with_a_longer_name'] + order[2:]
    names_of = (lambda k: longer if k >= 10 else order) if case == 'names change' else (lambda k: order)
    # Message k holds 0.5 k + j at index j; joint_3's NaN in message 5 (record 5 is k = 4).
    nan_at = 4 if case == 'nan in record 5' else None
    path = _joint_state_bag(tmp_path / 'bag', names_of,
                            lambda k: [np.nan if (k == nan_at and j == 0) else 0.5 * k + j for j in range(7)])
    if nan_at is not None:
        with pytest.raises(BagFormatError, match="record 5 on /joint_states: .*'joint_3'"):
            read_joint_bag(path, wanted)
        return
    bag = read_joint_bag(path, wanted)
    k = np.arange(20)
    expected = np.column_stack([0.5 * k + order.index(name) for name in wanted])
    assert np.array_equal(bag.positions, expected)
    assert np.array_equal(bag.stamps_ns, (100 + k) * 1_000_000_000 + 7 * k)


def test_a_urdf_arms_bag_is_read_by_its_models_joint_names_unless_told_others(fleet):
    # The made Franka bag names its seven joints as the URDF does; analyze's default names (the IRB 140's
    # six) give way to them, as in the nodes; six names given on purpose are refused, naming both counts.
    root, kinds = fleet
    franka = next(path for path, kind in kinds.items() if 'franka' in Path(path).name and kind in ('shake', 'hold'))
    params = load_params(share_path('config', 'franka_hand_box.yaml'))
    analysis, _ = analyze_file(franka, params, LogOptions())
    assert analysis.log.q.shape[1] == 8
    with pytest.raises(ValueError, match=r'--joint-names has 6 names .*has 7 arm joints'):
        analyze_file(franka, params, LogOptions(joint_names=tuple(f'j{i}' for i in range(1, 7))))


def test_an_events_speed_and_acceleration_are_the_largest_over_its_region_ends_included(fleet, analyzed):
    # Recomputed the plain way, a mask of the grid points start <= t <= end and the norm of every row.
    from slip_monitor.fleet.discover import FoundLog
    from slip_monitor.fleet.tables import event_rows
    path = next(path for path, document in analyzed.items() if document['result']['regions'])
    preset = read_custom_data(path).get('params') if Path(path).is_dir() else None
    params = load_params(share_path('config', preset) if preset else default_params_path())
    analysis, _ = analyze_file(path, params, LogOptions())
    rows = event_rows(FoundLog(path=path, log_id='x', kind='bag'), analysis, None)
    result = analysis.result
    assert len(rows) == len(result.regions) > 0
    for row, region in zip(rows, result.regions):
        inside = (result.t >= region.start) & (result.t <= region.end)
        assert row['max_speed_m_s'] == pytest.approx(np.max(np.linalg.norm(result.motion.nu[inside, :3], axis=1)),
                                                     rel=1e-12)
        assert row['max_acceleration_m_s2'] == pytest.approx(
            np.max(np.linalg.norm(result.motion.nu_dot[inside, :3], axis=1)), rel=1e-12)
