"""Parameter files: the thesis's values load; bad ones are refused with the key named."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from slip_monitor.model import load_params
from slip_monitor.model.params import default_params_path, params_from_dict

THESIS_FILE = default_params_path()


def document():
    return yaml.safe_load(Path(THESIS_FILE).read_text())


def write(tmp_path, doc):
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_thesis_values():
    p = load_params(THESIS_FILE)
    # Table 3.2, with the joint-6 offset of 3.8.2 and d6 = 65 + 169.9 mm.
    assert p.robot.d == (0.352, 0.0, 0.0, 0.380, 0.0, 0.2349, 0.0)
    assert p.robot.a == (0.070, 0.360, 0.0, 0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(p.robot.theta_offset, np.deg2rad([0, -90, 0, 0, 0, 26, 0]))
    np.testing.assert_allclose(p.robot.alpha, np.deg2rad([-90, 0, -90, 90, -90, -90, 0]))
    assert p.robot.joint_type[-1] == 'prismatic' and p.robot.joint_scale[-1] == 0.5
    # (4.4)-(4.9)
    assert (p.object.diameter, p.object.mass) == (0.0527, 0.0802)
    assert p.object.force_poly == (8.8273544e7, -2.8474703e6, 6.6616791e4, 1.5130557e2)
    assert (p.friction.mu, p.friction.contact_radius_c, p.friction.contact_radius_gamma) == (0.373, 8.8458815e-3,
                                                                                             0.3013398)
    assert p.friction.pressure_exponent == 4.0
    assert p.gripper.contact_offset == 0.0


@pytest.mark.parametrize('section, key, value, message', [
    ('friction', 'mu', -0.2, r'friction\.mu=-0\.2; expected 0 < mu <= 2'),
    ('friction', 'mu', 'high', r"friction\.mu='high'; expected a number"),
    ('object', 'mass', 0.0, r'object\.mass=0\.0; expected 0 < mass <= 100'),
    ('object', 'diameter', float('nan'), r'object\.diameter=nan'),
    ('simulation', 'step', 0.0, r'simulation\.step=0\.0; expected 0 < step <= 1'),
    ('simulation', 'mode', 'fast', r"simulation\.mode='fast'; expected one of direct, reference"),
    ('robot', 'd', [0.352, 0.0], r'robot\.d has 2 entries; expected 7'),
    ('robot', 'joint_type', ['revolute'] * 7, r'robot\.joint_type\[6\]=.revolute.; the last joint is the finger gap'),
    ('estimation', 'window', 3, r'estimation\.window=3'),
    ('friction', 'mue', 0.3, r'friction\.mue is not a known key'),
])
def test_bad_values_name_the_key(tmp_path, section, key, value, message):
    doc = document()
    block = doc['/**']['ros__parameters']
    if key == 'joint_type':
        block['robot'].update({key: value})
    else:
        block[section][key] = value
    with pytest.raises(ValueError, match=message):
        load_params(write(tmp_path, doc))


def test_missing_key_and_section(tmp_path):
    doc = document()
    del doc['/**']['ros__parameters']['friction']['mu']
    with pytest.raises(ValueError, match=r'friction\.mu is missing'):
        load_params(write(tmp_path, doc))
    doc = document()
    del doc['/**']['ros__parameters']['object']
    with pytest.raises(ValueError, match='object section is missing'):
        load_params(write(tmp_path, doc))


def test_not_a_parameter_file(tmp_path):
    path = tmp_path / 'other.yaml'
    path.write_text('just: [a, list]\n')
    with pytest.raises(ValueError, match='expected one ros__parameters block'):
        load_params(path)
    path.write_text('a: [unclosed\n')
    with pytest.raises(ValueError, match='not valid YAML'):
        load_params(path)


def test_node_sections_are_ignored():
    raw = document()['/**']['ros__parameters']
    raw['monitor'] = {'warn_quality': 0.8}
    assert params_from_dict(raw) == load_params(THESIS_FILE)


def test_a_urdf_robot_from_a_file_keeps_its_dh_keys_hashable(tmp_path):
    doc = document()
    doc['/**']['ros__parameters']['robot'].update(source='urdf_file', urdf_file='../urdf/irb140_pg70.urdf')
    path = tmp_path / 'config'
    path.mkdir()
    params = load_params(write(path, doc))
    assert hash(params.robot) == hash(params.robot)
    assert params.robot.urdf_file == str((path / '../urdf/irb140_pg70.urdf').resolve())
