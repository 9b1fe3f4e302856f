"""Files that are not joint logs get one short line naming the file, whatever they hold."""

import os

import numpy as np
import pytest

from slip_monitor.logs.bag import BagFormatError, read_joint_bag, write_joint_bag
from slip_monitor.logs.joint_log import LogFormatError, read_joint_log
from slip_monitor.logs.replay_schedule import load_replay_source

ARM = [f'joint_{i}' for i in range(1, 7)]
# Longest message we accept for a bad file [characters]: a line a terminal shows whole, path included.
SHORT = 300
HEADER = 't_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,q7_mm'


def refused(path):
    with pytest.raises(LogFormatError) as err:
        read_joint_log(path)
    text = str(err.value)
    assert len(text.splitlines()) == 1 and len(text) < SHORT, text
    assert str(path) in text
    return text


@pytest.mark.parametrize('name, content, words', [
    ('random.csv', np.random.default_rng(5).bytes(5000), 'not UTF-8'),
    ('nul.csv', b't_s,q1_deg\n' + b'\x00' * 5000, 'binary data'),
    ('json.csv', ('{"t_s": "' + 'ab' * 2000 + '", "q": [' + ', '.join(str(k) for k in range(1500)) + ']}').encode(),
     'characters'),
    ('wide.csv', (HEADER.replace('q1_deg,', '') + ',' + ','.join(f'x{k}_deg' for k in range(900))).encode(),
     '(907 columns)'),
    ('cell.csv', (HEADER + '\n0.0,' + '7' * 4000 + 'x,0,0,0,0,0,45.7\n').encode(), 'is not a number'),
    ('tail.csv', ('t' * 5000 + '_s,q1_deg\n').encode(), 'missing column'),
])
def test_a_file_that_is_no_log_gets_one_short_line(tmp_path, name, content, words):
    path = tmp_path / name
    path.write_bytes(content)
    assert words in refused(path)


def test_a_folder_is_not_read_as_a_csv(tmp_path):
    assert 'a folder; expected a CSV joint log' in refused(tmp_path)


def test_no_log_and_a_folder_without_metadata_are_named_plainly(tmp_path):
    for empty in ('', ' '):
        with pytest.raises(ValueError, match=r"replay.log='\s*'; expected a CSV joint log or a rosbag2 bag"):
            load_replay_source(empty, ARM)
    (tmp_path / 'bare').mkdir()
    with pytest.raises(BagFormatError, match='bare: a folder without metadata.yaml, so not a rosbag2 bag; it holds '
                                             r'no \.mcap or \.db3 file either'):
        load_replay_source(tmp_path / 'bare', ARM)
    write_joint_bag(tmp_path / 'bag', [1, 2], ARM, np.zeros((2, 6)))
    os.remove(tmp_path / 'bag' / 'metadata.yaml')
    storage = next((tmp_path / 'bag').glob('*.mcap'))
    with pytest.raises(BagFormatError, match=rf'give its storage file instead \({storage.name}\)'):
        read_joint_bag(tmp_path / 'bag', ARM)
    assert read_joint_bag(storage, ARM).positions.shape == (2, 6)
