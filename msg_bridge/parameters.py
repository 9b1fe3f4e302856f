"""ROS parameters <-> nested dicts shaped like the parameter files.

A parameter file nests sections (``object: diameter: ...``); ROS names the
same value ``object.diameter``. :func:`declare_section` declares one
section of a settings dataclass (:mod:`slip_monitor.settings`) with typed,
ranged descriptors; :func:`declare_tree` declares free-form sections (the
model's) with typed, read-only descriptors, their ranges being checked by
``slip_monitor.model.params_from_dict`` at start-up. Both turn every ROS
refusal (wrong type, out of range) into a ValueError that names the
parameter and what it accepts. :func:`check_unknown_parameters` names the
parameters a file or ``-p`` gave a node that it never declared (a misspelt
``object.mas``), as a warning, or as a refusal when the node's
``<section>.strict_parameters`` is true.
"""

import math
from dataclasses import fields

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import InvalidParameterTypeException, ParameterException

from slip_monitor.model.uncertainty import uncertainty_from_dict
from slip_monitor.settings import allowed, package_sections

_TYPE_NAMES = {ParameterType.PARAMETER_BOOL: 'a bool', ParameterType.PARAMETER_INTEGER: 'an integer',
               ParameterType.PARAMETER_DOUBLE: 'a double (write 1.0, not 1)',  # the usual slip in YAML and -p
               ParameterType.PARAMETER_STRING: 'a string', ParameterType.PARAMETER_STRING_ARRAY: 'a list of strings',
               ParameterType.PARAMETER_DOUBLE_ARRAY: 'a list of doubles', ParameterType.PARAMETER_INTEGER_ARRAY:
               'a list of integers', ParameterType.PARAMETER_BOOL_ARRAY: 'a list of bools'}
_FIELD_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
                tuple: ParameterType.PARAMETER_STRING_ARRAY, list: ParameterType.PARAMETER_DOUBLE_ARRAY}


def value_type(value):
    """ParameterType of a YAML value (lists by their first item; an empty list is a string list)."""
    if isinstance(value, (list, tuple)):
        first = value[0] if value else ''
        return {bool: ParameterType.PARAMETER_BOOL_ARRAY, int: ParameterType.PARAMETER_INTEGER_ARRAY,
                float: ParameterType.PARAMETER_DOUBLE_ARRAY}.get(type(first), ParameterType.PARAMETER_STRING_ARRAY)
    return {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
            float: ParameterType.PARAMETER_DOUBLE}.get(type(value), ParameterType.PARAMETER_STRING)


def _declare(node, name, default, descriptor):
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except InvalidParameterTypeException as err:
        raise ValueError(f'parameter {name}: {err}; expected {_TYPE_NAMES[descriptor.type]}') from None
    except ParameterException as err:
        raise ValueError(f'parameter {name}: {err}; expected {descriptor.additional_constraints}') from None
    return list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else value


def field_descriptor(name, f):
    """ParameterDescriptor of a settings dataclass field (type, range or choices, read-only unless dynamic)."""
    spec = f.metadata
    kind = _FIELD_TYPES[f.type]
    descriptor = ParameterDescriptor(name=name, type=kind, description=spec['doc'], read_only=not spec['dynamic'],
                                     additional_constraints=allowed(spec, name))
    finite = math.isfinite(spec['lo']) and math.isfinite(spec['hi'])
    if kind == ParameterType.PARAMETER_DOUBLE and finite:
        # ROS ranges are closed; open ends are checked by the dataclass.
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(spec['lo']),
                                                              to_value=float(spec['hi']), step=0.0)]
    elif kind == ParameterType.PARAMETER_INTEGER and finite:
        descriptor.integer_range = [IntegerRange(from_value=int(spec['lo']), to_value=int(spec['hi']), step=1)]
    return descriptor


def declare_section(node, section, cls, defaults):
    """Declare ``section.<field>`` for every field of dataclass cls; returns {field: value}.

    defaults: {field: value} (from config/nodes.yaml).
    """
    values = {}
    for f in fields(cls):
        name = f'{section}.{f.name}'
        if f.name not in defaults:
            raise ValueError(f'parameter {name} has no default in the nodes\' settings file')
        values[f.name] = _declare(node, name, defaults[f.name], field_descriptor(name, f))
    return values


def flatten(tree, prefix=''):
    """{'a': {'b': 1}} -> {'a.b': 1}."""
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def nest(flat):
    """{'a.b': 1} -> {'a': {'b': 1}}."""
    tree = {}
    for name, value in flat.items():
        *sections, key = name.split('.')
        branch = tree
        for section in sections:
            branch = branch.setdefault(section, {})
        branch[key] = value
    return tree


def declare_tree(node, tree, description, dynamic=()):
    """Declare every leaf of a nested dict with its YAML type, read-only unless named in dynamic; returns the values."""
    values = {}
    for name, default in flatten(tree).items():
        kind = value_type(default)
        descriptor = ParameterDescriptor(name=name, type=kind, description=description,
                                         read_only=name not in dynamic)
        values[name] = _declare(node, name, default, descriptor)
    return nest(values)


def declare_given(node, section, description):
    """Declare read-only, with its own type, every parameter given to node (file, -p) under ``section.``.

    For a section whose keys the file decides (the calibrated uncertainty). Returns them nested,
    {} when none was given.
    """
    given = {name: parameter.value for name, parameter in node._parameter_overrides.items()
             if name.startswith(f'{section}.')}
    values = {}
    for name, value in given.items():
        value = list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else value
        descriptor = ParameterDescriptor(name=name, type=value_type(value), description=description, read_only=True)
        values[name] = _declare(node, name, value, descriptor)
    return nest(values)


def declare_uncertainty(node, params):
    """The Uncertainty given to node under ``uncertainty.`` (read-only; unknown when none was given).

    ValueError naming the parameter when the section does not fit params.
    """
    try:
        return uncertainty_from_dict(declare_given(node, 'uncertainty', 'calibrated uncertainty (doc/uncertainty.md)'),
                                     params)
    except ValueError as err:
        raise ValueError(f'parameter {err}') from None


def unknown_parameters(node, foreign_sections=()):
    """Sorted names given to node (parameter files, -p) that it did not declare.

    A name in one of foreign_sections that the node declares nothing in is
    another node's setting in a shared file (``/**``), not a mistake, and is
    left out.
    """
    # rclpy keeps every override addressed to the node here, declared or not; it has no public accessor.
    given = node._parameter_overrides
    own = {name.split('.', 1)[0] for name in node.list_parameters([], 0).names if '.' in name}
    return sorted(name for name in given if not node.has_parameter(name)
                  and not ('.' in name and name.split('.', 1)[0] in set(foreign_sections) - own))


def check_unknown_parameters(node):
    """Warn naming each unknown parameter of node; ValueError instead when it declared a true *.strict_parameters."""
    unknown = unknown_parameters(node, package_sections())
    if not unknown:
        return
    strict = [name for name in node.list_parameters([], 0).names if name.endswith('.strict_parameters')
              and node.get_parameter(name).value]
    text = (f'unknown parameter{"s" if len(unknown) > 1 else ""} {", ".join(unknown)}: {node.get_name()} '
            'reads no such parameter (misspelt, or in the wrong section?)')
    if strict:
        raise ValueError(f'{text}; refused because {strict[0]} is true')
    node.get_logger().warning(text)
