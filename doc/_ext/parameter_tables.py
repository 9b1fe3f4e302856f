"""The manual's parameter tables, built from what declares the parameters, so they cannot drift from it.

Two sources, each the one the nodes declare from:

- the nodes' settings: a frozen dataclass per section of ``config/nodes.yaml``
  whose fields carry their description and range (``slip_monitor/settings.py``
  and the classes built on its ``setting()``); a class is found by the
  ``_validate(self, '<section>')`` call in its ``__post_init__``, so a new
  node's settings get a table without a list to update here;
- the model: the parameter file ``config/irb140_pg70_ball.yaml`` itself (every
  key the nodes declare read-only, its value and the comments on it), and the
  model's dataclasses for keys the file leaves out.

Rows are tuples of strings; ``doc/_ext/slip_tables.py`` turns them into
tables and ``test/test_docs.py`` checks them against the declarations.
"""

import ast
import functools
import importlib
import math
from dataclasses import MISSING, fields, is_dataclass
from pathlib import Path

from ruamel.yaml import YAML

import slip_monitor
from slip_monitor.model.params import _DEGREE_KEYS, Params, default_params_path, ros_parameters
from slip_monitor.settings import allowed, node_defaults, nodes_config_path

SETTINGS_HEADER = ('parameter', 'default', 'type', 'allowed', 'meaning')
MODEL_HEADER = ('parameter', 'value in the thesis set-up', 'meaning (the file\'s comments)')
_TYPE_NAMES = {bool: 'bool', int: 'integer', float: 'double', str: 'string', tuple: 'list of names',
               list: 'list of doubles'}


def show(value):
    """A value as the parameter files write it."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return value if value else "''"
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(show(v) for v in value) + ']'
    return repr(value) if isinstance(value, float) else str(value)


@functools.cache
def settings_classes():
    """{section: settings dataclass} for every class whose __post_init__ validates a section by name."""
    root = Path(slip_monitor.__file__).parent
    found = {}
    for path in sorted(root.rglob('*.py')):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.ClassDef):
                continue
            for call in ast.walk(node):
                if (isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id == '_validate'
                        and len(call.args) == 2 and isinstance(call.args[1], ast.Constant)):
                    module = '.'.join(path.relative_to(root.parent).with_suffix('').parts)
                    found[call.args[1].value] = getattr(importlib.import_module(module), node.name)
    return found


def settings_rows(section):
    """One row per field of the section's settings dataclass, with its default from config/nodes.yaml."""
    cls = settings_classes()[section]
    defaults = node_defaults(section)
    rows = []
    for f in fields(cls):
        spec = f.metadata
        meaning = spec['doc'] + ('; changeable at run time' if spec['dynamic'] else '')
        limits = allowed(spec, f.name)
        if f.type is list and (spec['lo'] > -math.inf or spec['hi'] < math.inf):
            limits = f'each: {limits}'
        rows.append((f'{section}.{f.name}', show(defaults.get(f.name, '(none)')), _TYPE_NAMES[f.type],
                     limits or 'any', meaning))
    # A key the node declares by itself, outside its settings class: described by its comment in the file.
    names = {f.name for f in fields(cls)}
    mapping = ros_parameters(YAML().load(nodes_config_path().read_text()), nodes_config_path())[section]
    for key in mapping:
        if key not in names:
            comment = _split_token(mapping, key)[0]
            rows.append((f'{section}.{key}', show(defaults[key]), _value_type(defaults[key]), 'see meaning',
                         f'{comment} (checked by the node, not in its settings class)'.lstrip()))
    return rows


def _value_type(value):
    if isinstance(value, list):
        return 'list of doubles' if value and isinstance(value[0], (int, float)) else 'list of names'
    return _TYPE_NAMES[type(value)]


def node_sections():
    """The sections of config/nodes.yaml: the nodes' settings."""
    return sorted(ros_parameters(YAML(typ='safe').load(nodes_config_path().read_text()), nodes_config_path()))


def _comment_text(text):
    """The words of YAML comment lines, without their '#' marks, as one line."""
    lines = (line.strip() for line in text.splitlines())
    return ' '.join(line.lstrip('#').strip() for line in lines if line.startswith('#') and line.lstrip('#').strip())


def _block_comment(mapping):
    """The comment lines between a mapping's key and its first entry."""
    tokens = (mapping.ca.comment or [None, None])[1] or ()
    return _comment_text(''.join(token.value for token in tokens))


def _split_token(mapping, key):
    """(comment on the key's own line, the full-line comments after it) from ruamel's comment slots."""
    slots = mapping.ca.items.get(key)
    token = slots[2] if slots and len(slots) > 2 else None
    if token is None:
        return '', ''
    if mapping.lc.key(key)[0] == token.start_mark.line:
        first, _, rest = token.value.partition('\n')
        return _comment_text(first), _comment_text(rest)
    return '', _comment_text(token.value)


def _walk(mapping, prefix, before):
    """(name, value, comment) for every leaf of a ruamel mapping; before: comment text above its first key."""
    rows = []
    for key in mapping:
        value = mapping[key]
        own, after = _split_token(mapping, key)
        name = f'{prefix}.{key}'
        if hasattr(value, 'items'):
            rows.extend(_walk(value, name, ' '.join(t for t in (before, own, _block_comment(value)) if t)))
        else:
            rows.append((name, show(value), ' '.join(t for t in (before, own) if t)))
        before = after
    return rows


def model_document(path=None):
    """The ros__parameters mapping of a model parameter file, with its comments (ruamel round trip)."""
    path = Path(path or default_params_path())
    document = YAML().load(path.read_text())
    return ros_parameters(document, path)


def model_sections():
    """The model's sections, in the order the Params dataclass holds them."""
    return [f.name for f in fields(Params)]


def _model_fields(section):
    return {f.name: f for f in fields(next(f.type for f in fields(Params) if f.name == section))}


def _preset_rows(section, path):
    """{name: [(file name, value, comment)]} of the section's keys in the other model parameter files (presets)."""
    found = {}
    thesis = Path(path or default_params_path()).resolve()
    for other in sorted(thesis.parent.glob('*.yaml')):
        if other.resolve() in (thesis, nodes_config_path().resolve()):
            continue
        mapping = model_document(other).get(section)
        if mapping is None:
            continue
        for name, value, comment in _walk(mapping, section, _block_comment(mapping)):
            found.setdefault(name, []).append((other.name, value, comment))
    return found


def _defaults(prefix, value):
    """[(name, default)]: a nested settings dataclass (gripper.grip_force) as its leaves."""
    if is_dataclass(value):
        return [leaf for f in fields(value) for leaf in _defaults(f'{prefix}.{f.name}', getattr(value, f.name))]
    return [(prefix, value)]


def model_rows(section, path=None):
    """One row per key of a section of the model's parameter file, then the section's keys the file leaves out.

    A key the file leaves out shows its default, and where a preset
    (another config/*.yaml) sets it, the preset's value and comment.
    """
    tree = model_document(path)
    mapping = tree.get(section) if section in tree else None
    rows = []
    if mapping is not None:
        rows = _walk(mapping, section, _block_comment(mapping))
    # A file key in degrees stands for the model's field in radians (params.py converts at that edge).
    file_keys = {field: key for (name, key), field in _DEGREE_KEYS.items() if name == section}
    in_file = {name.split('.')[1] for name, _, _ in rows}
    presets = _preset_rows(section, path)
    for name, f in _model_fields(section).items():
        key = file_keys.get(name, name)
        if key in in_file:
            continue
        default = f.default if f.default is not MISSING else f.default_factory()
        for leaf, value in _defaults(f'{section}.{key}', default):
            seen = presets.get(leaf, [])
            meaning = '; '.join(f'{file}: {value}' + (f' ({comment})' if comment else '')
                                for file, value, comment in seen)
            rows.append((leaf, f'not in the file (default {show(value)})', meaning))
    return rows


def model_fields_undocumented(section, path=None):
    """Fields of the model's section dataclass that no row of model_rows names (should be empty)."""
    fields_by_key = {key: field for (name, key), field in _DEGREE_KEYS.items() if name == section}
    documented = {name.split('.')[1] for name, _, _ in model_rows(section, path)}
    return sorted(set(_model_fields(section)) - {fields_by_key.get(name, name) for name in documented})
