"""The grasp parameters (object, grip force, patch and limit): defaults, validation and the helpers."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from slip_monitor.model import load_params, params_from_dict
from slip_monitor.model.dynamics import object_inertia
from slip_monitor.model.friction import grip_force
from slip_monitor.model.params import (default_params_path, object_width, ros_parameters, schema_defaults,
                                       with_defaults)

THESIS_FILE = default_params_path()
THESIS = load_params(THESIS_FILE)


def tree(**changes):
    """The thesis's parameter tree with {'section.key': value} (dotted, nested allowed) changed."""
    raw = ros_parameters(yaml.safe_load(Path(THESIS_FILE).read_text()))
    for dotted, value in changes.items():
        section, *keys = dotted.split('.')   # section.key, or gripper.grip_force.key
        target = raw[section] if len(keys) == 1 else raw[section].setdefault(keys[0], {})
        target[keys[-1]] = value
    return raw


def test_the_thesis_file_keeps_the_thesis_grasp():
    assert THESIS.object.inertia == 'soft_sphere' and THESIS.object.com_offset == (0.0, 0.0, 0.0)
    assert THESIS.object.width_m == THESIS.object.diameter == 0.0527
    assert THESIS.gripper.grip_force.source == 'polynomial'
    assert (THESIS.friction.patch, THESIS.friction.limit) == ('power_law', 'ellipsoid')
    assert THESIS.gripper.effort_joint == 'finger_joint_1'


def test_schema_defaults_fill_what_a_file_leaves_out():
    merged = with_defaults({'object': {'mass': 0.5}, 'gripper': {'grip_force': {'source': 'constant'}}})
    assert merged['object']['mass'] == 0.5 and merged['object']['inertia'] == 'soft_sphere'
    assert merged['gripper']['grip_force'] == {**schema_defaults()['gripper']['grip_force'], 'source': 'constant'}
    assert 'alpha' not in merged['robot'] and 'mu' not in merged['friction']   # degrees, and required keys
    # The thesis's file with every default filled in is the same set of parameters.
    assert params_from_dict(with_defaults(tree())) == THESIS


@pytest.mark.parametrize('changes, message', [
    ({'object.inertia': 'cube'}, r"object\.inertia='cube'; expected one of soft_sphere, sphere"),
    ({'object.inertia': 'box'}, r'object\.size=\[0\.0, 0\.0, 0\.0\]; expected three sides'),
    ({'object.inertia': 'cylinder', 'object.radius': 0.03}, r'object\.length=0\.0; expected 0 < length'),
    ({'object.inertia': 'tensor', 'object.tensor': [1e-3, 1e-3, 3e-3, 0.0, 0.0, 0.0], 'object.width': 0.05},
     r'I_3 <= I_1 \+ I_2'),
    ({'object.inertia': 'tensor', 'object.tensor': [1e-3, 1e-3, 1e-3, 2e-3, 0.0, 0.0], 'object.width': 0.05},
     r'expected a positive definite inertia'),
    ({'object.inertia': 'tensor', 'object.tensor': [1e-3] * 3 + [0.0] * 3}, r'object\.width=0\.0; expected 0 < width'),
    ({'object.com_offset': [0.0, 1.5, 0.0]}, r'object\.com_offset\[1\]=1\.5; expected -1 <= com_offset\[1\] <= 1'),
    ({'object.axis': 'w'}, r"object\.axis='w'; expected one of x, y, z"),
    ({'gripper.grip_force.source': 'servo'}, r"gripper\.grip_force\.source='servo'; expected one of polynomial"),
    ({'gripper.grip_force.source': 'constant'}, r"gripper\.grip_force\.force=0\.0; expected force > 0"),
    ({'gripper.grip_force.source': 'measured'}, r'force > 0 .*the fallback for a stale reading'),
    ({'gripper.grip_force.force': 30.0, 'gripper.grip_force.max_force': 20.0}, r'expected force <= max_force=20'),
    ({'gripper.grip_force.effort_scale': 0.0}, r'effort_scale=0\.0; expected a non-zero scale'),
    ({'gripper.grip_force.on_stale': 'zero'}, r"on_stale='zero'; expected one of fallback, skip"),
    ({'gripper.grip_force.stale': 0.1}, r'gripper\.grip_force\.stale is not a known key'),
    ({'object.force_poly': []}, r'object\.force_poly is empty; gripper\.grip_force\.source polynomial needs'),
    ({'friction.patch': 'fixed'}, r'friction\.pad_radius=0\.0; expected 0 < pad_radius <= 1'),
    ({'friction.contact_radius_c': 0.0}, r'friction\.contact_radius_c=0\.0; expected 0 < contact_radius_c'),
    ({'friction.limit': 'cone'}, r"friction\.limit='cone'; expected one of ellipsoid, limit_surface"),
    ({'friction.limit': 'limit_surface', 'friction.pressure_exponent': 0.5},
     r'friction\.pressure_exponent=0\.5; expected >= 1 with limit limit_surface'),
])
def test_bad_grasp_values_name_the_key(changes, message):
    with pytest.raises(ValueError, match=message):
        params_from_dict(tree(**changes))


def test_a_rigid_box_and_a_force_controlled_gripper_need_no_ball():
    raw = tree(**{'object.inertia': 'box', 'object.size': [0.06, 0.05, 0.2], 'object.force_poly': [],
                  'gripper.grip_force.source': 'constant', 'gripper.grip_force.force': 20.0,
                  'friction.patch': 'fixed', 'friction.pad_radius': 0.01})
    del raw['object']['diameter'], raw['friction']['contact_radius_c'], raw['friction']['contact_radius_gamma']
    params = params_from_dict(raw)
    assert params.object.width_m == 0.05 and params.friction.pad_radius == 0.01


def _object(**changes):
    return params_from_dict(tree(**{f'object.{key}': value for key, value in changes.items()})).object


def test_primitive_inertias_by_hand():
    m = THESIS.object.mass
    # (3.25): x_e = d_e / 2 across, the squeezed semi-axis q_7 / 2 along y.
    x_e, gap = 0.0527 / 2, 0.05
    across = m * ((gap / 2) ** 2 + x_e**2) / 5
    np.testing.assert_allclose(object_inertia(THESIS.object, gap), np.diag([across, 2 * m * x_e**2 / 5, across]),
                               rtol=1e-14)
    np.testing.assert_allclose(object_inertia(_object(inertia='sphere', radius=0.1), gap), np.eye(3) * 0.4 * m * 0.01,
                               rtol=1e-14)
    # A 0.06 x 0.05 x 0.2 m box: I_xx = m (0.05^2 + 0.2^2) / 12 ...
    box = _object(inertia='box', size=[0.06, 0.05, 0.2])
    np.testing.assert_allclose(np.diag(object_inertia(box, gap)),
                               m / 12 * np.array([0.0025 + 0.04, 0.0036 + 0.04, 0.0036 + 0.0025]), rtol=1e-14)
    cylinder = _object(inertia='cylinder', radius=0.04, length=0.25, axis='x')
    np.testing.assert_allclose(np.diag(object_inertia(cylinder, gap)),
                               [m * 0.0016 / 2] + [m * (3 * 0.0016 + 0.0625) / 12] * 2, rtol=1e-14)
    tensor = _object(inertia='tensor', tensor=[3e-3, 4e-3, 5e-3, 1e-4, -2e-4, 3e-4], width=0.05)
    np.testing.assert_array_equal(object_inertia(tensor, gap),
                                  [[3e-3, 1e-4, -2e-4], [1e-4, 4e-3, 3e-4], [-2e-4, 3e-4, 5e-3]])


def test_the_width_along_the_closing_axis():
    assert object_width(_object(inertia='box', size=[0.06, 0.05, 0.2])) == 0.05
    assert object_width(_object(inertia='cylinder', radius=0.04, length=0.25, axis='z')) == 0.08
    assert object_width(_object(inertia='cylinder', radius=0.04, length=0.25, axis='y')) == 0.25
    assert object_width(_object(inertia='sphere', radius=0.03)) == 0.06
    assert object_width(_object(inertia='sphere', radius=0.03, width=0.055)) == 0.055   # a squeezed one, as given


def test_grip_force_of_each_source():
    gaps = np.array([0.03, 0.05, 0.0527, 0.07])
    expected = [np.polyval([*THESIS.object.force_poly, 0.0], 0.0527 - gap) if gap < 0.0527 else 0.0 for gap in gaps]
    np.testing.assert_allclose(grip_force(gaps, THESIS), expected, rtol=1e-13)
    constant = params_from_dict(tree(**{'gripper.grip_force.source': 'constant', 'gripper.grip_force.force': 12.5}))
    assert grip_force(gaps, constant).tolist() == [12.5, 12.5, 0.0, 0.0]
    measured = params_from_dict(tree(**{'gripper.grip_force.source': 'measured', 'gripper.grip_force.force': 7.0}))
    readings = np.array([3.0, np.nan, 9.0, 9.0])
    assert grip_force(gaps, measured, readings).tolist() == [3.0, 7.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r'measured\.shape=\(2,\); expected \(4,\)'):
        grip_force(gaps, measured, readings[:2])
