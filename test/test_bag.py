"""rosbag2 JointState bags through rosbags: both storages, the CSV converter, clear errors."""

import argparse

import numpy as np
import pytest

from slip_monitor.commands import log_to_bag
from slip_monitor.logs.bag import BagFormatError, read_custom_data, read_joint_bag, write_joint_bag
from slip_monitor.logs.joint_log import read_joint_log, write_joint_log
from slip_monitor.logs.motion_log import read_motion_log
from slip_monitor.logs.replay_schedule import load_replay_source
from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path
from slip_monitor.report.log_analysis import analyze_log

ARM = [f'joint_{i}' for i in range(1, 7)]
# As the reconstructed experiments carry them (data/README.md); motion_start_s keeps its CSV spelling.
META = {'experiment': 'UD-7', 'source': 'test', 'motion': 'throw', 'motion_start_s': '0.100'}


def small_log(path, samples=40):
    t = np.arange(samples) * 0.01
    q = np.column_stack([np.sin(t + i) for i in range(6)] + [np.full(samples, 0.0457)])
    write_joint_log(path, t, q, meta=META)
    return read_joint_log(path)


def convert(log_path, bag_path, *extra):
    parser = argparse.ArgumentParser()
    log_to_bag.register(parser.add_subparsers())
    args = parser.parse_args(['log-to-bag', str(log_path), str(bag_path), *extra])
    return args.func(args)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_log_to_bag_round_trip(tmp_path, storage):
    log = small_log(tmp_path / 'log.csv')
    assert convert(tmp_path / 'log.csv', tmp_path / 'bag', '--storage', storage, '--start', '5') == 0
    suffix = '.mcap' if storage == 'mcap' else '.db3'
    assert len(list((tmp_path / 'bag').glob(f'*{suffix}'))) == 1
    bag = read_joint_bag(tmp_path / 'bag', ARM, optional=('gripper_finger_gap',))
    assert bag.names == tuple(ARM) + ('gripper_finger_gap',)
    assert np.array_equal(bag.stamps_ns, np.round((log.t + 5) * 1e9).astype(np.int64))
    assert np.allclose(bag.positions, log.q, atol=1e-9)
    assert bag.meta == META == log.meta
    storage_file = next((tmp_path / 'bag').glob(f'*{suffix}'))
    from_file = load_replay_source(storage_file, ARM, 'gripper_finger_gap')
    assert np.array_equal(from_file.positions, bag.positions)
    assert from_file.meta == META


def test_analyze_bag_reads_the_logs_metadata_like_the_csv(tmp_path):
    small_log(tmp_path / 'log.csv')
    assert convert(tmp_path / 'log.csv', tmp_path / 'bag', '--start', '5') == 0
    params = load_params(default_params_path())
    from_csv, from_bag = (analyze_log(read_motion_log(tmp_path / name), params) for name in ('log.csv', 'bag'))
    assert (from_bag.experiment, from_bag.motion, from_bag.motion_start) == ('UD-7', 'throw', 0.1)
    assert from_bag.tolerance_pct == from_csv.tolerance_pct == 5e-4
    assert np.allclose(from_bag.result.t, from_csv.result.t)
    assert np.allclose(from_bag.result.quality_contacts, from_csv.result.quality_contacts, atol=1e-9)


def test_bag_without_gripper_joint_or_metadata_gives_arm_only(tmp_path):
    write_joint_bag(tmp_path / 'bag', [1, 2], ARM, np.zeros((2, 6)))
    bag = read_joint_bag(tmp_path / 'bag', ARM, optional=('gripper_finger_gap',))
    assert bag.names == tuple(ARM) and bag.positions.shape == (2, 6)
    assert bag.meta == {}


def test_metadata_of_a_storage_file_comes_from_its_own_folder_only(tmp_path):
    write_joint_bag(tmp_path / 'bag', [1, 2], ARM, np.zeros((2, 6)), meta={'experiment': 'UD-1'})
    storage_file = next((tmp_path / 'bag').glob('*.mcap'))
    assert read_custom_data(storage_file) == {'experiment': 'UD-1'}
    moved = tmp_path / 'bag' / 'other.mcap'
    storage_file.rename(moved)
    assert read_custom_data(moved) == {}
    (tmp_path / 'bag' / 'metadata.yaml').write_text('rosbag2_bagfile_information: [')
    with pytest.raises(BagFormatError, match='metadata.yaml: not a readable rosbag2 metadata file'):
        read_custom_data(moved)
    with pytest.raises(ValueError, match=r"meta\['motion_start_s'\]=1.0; rosbag2 custom_data holds strings only"):
        write_joint_bag(tmp_path / 'new', [1], ARM, np.zeros((1, 6)), meta={'motion_start_s': 1.0})


def test_unknown_topic_and_missing_joint_named(tmp_path):
    write_joint_bag(tmp_path / 'bag', [1, 2], ARM[:5], np.zeros((2, 5)), topic='/arm')
    with pytest.raises(BagFormatError, match=r"no topic '/joint_states' \(topics: /arm\)"):
        read_joint_bag(tmp_path / 'bag', ARM)
    with pytest.raises(BagFormatError, match=r"record 1 on /arm: JointState lacks joint 'joint_6'"):
        read_joint_bag(tmp_path / 'bag', ARM, topic='/arm')


def test_not_a_bag_and_existing_target_refused(tmp_path):
    (tmp_path / 'broken.mcap').write_bytes(b'not an mcap file')
    with pytest.raises(BagFormatError, match='broken.mcap: not a readable rosbag2 bag'):
        read_joint_bag(tmp_path / 'broken.mcap', ARM)
    (tmp_path / 'exists').mkdir()
    with pytest.raises(ValueError, match='already exists'):
        write_joint_bag(tmp_path / 'exists', [1], ARM, np.zeros((1, 6)))
