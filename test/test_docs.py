"""The manual (doc/, README.md) cannot rot: it builds without a warning, its parameter tables are what the
nodes declare, every parameter it names exists, its commands and Python blocks run, and the shipped
layouts name the monitor's real topics and fields.

The conventions these tests hold the pages to are in doc/development.md, "These pages".
"""

import ast
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import fields
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / 'doc'
PAGES = sorted(DOC.glob('*.md')) + [ROOT / 'README.md']
sys.path.insert(0, str(DOC / '_ext'))
import parameter_tables  # noqa: E402  (doc/_ext: the generator the Sphinx extension uses)

from msg_bridge.grasp_outputs import CONTACT_FRAMES, STATE_FIELDS  # noqa: E402
from slip_monitor.model.params import default_params_path, ros_parameters  # noqa: E402
from slip_monitor.settings import node_defaults  # noqa: E402

INSTALLED = os.environ.get('SLIP_MONITOR_INSTALL_PREFIX')
RUN_LANGUAGES = ('bash', 'sh', 'shell', 'console', 'python')
# A block that installs packages or changes the machine is never run: it must say so with a not-run mark.
INSTALLS = re.compile(r'^\s*(sudo\s|pip3?\s|python3?\s+-m\s+pip\s|apt(-get)?\s|rosdep\s)', re.M)
NOT_RUN = re.compile(r'#\s*not run:\s*(\S.*)')
BLOCK_TIMEOUT = 300     # s; a block should take seconds
# Folders a block may read (copied, so a block that writes cannot touch the source tree).
SCRATCH_FOLDERS = ('config', 'data', 'urdf', 'test')
# Names in the pages that look like parameters but are not: the misspelling the monitor warns about, and a
# function of the model's robot module.
NOT_PARAMETERS = {'object.mas', 'robot.contact_placement'}
FILE_SUFFIXES = {'md', 'py', 'yaml', 'yml', 'xml', 'json', 'png', 'csv', 'rviz', 'launch', 'urdf', 'txt', 'mcap'}
MONITOR_NODE = '/slip_monitor/'
# Topics the layouts read that other nodes publish (robot_state_publisher, every node's /diagnostics).
OTHER_TOPICS = {'/robot_description', '/tf', '/tf_static', '/diagnostics'}


def _sphinx_missing():
    return [name for name in ('sphinx', 'myst_parser') if importlib.util.find_spec(name) is None]


# -- the build ---------------------------------------------------------------------------------------------

def test_sphinx_build_has_no_warnings(tmp_path):
    missing = _sphinx_missing()
    if missing:
        pytest.fail(f'{", ".join(missing)} not installed; both requirements files list them')
    result = subprocess.run([sys.executable, '-m', 'sphinx', '-W', '--keep-going', '-q', '-j', '1', '-b', 'html',
                             str(DOC), str(tmp_path / 'html')], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr + result.stdout
    built = {path.stem for path in (tmp_path / 'html').glob('*.html')}
    assert {page.stem for page in DOC.glob('*.md')} <= built, 'a page was not built (the index globs doc/*.md)'


# -- the parameter tables ------------------------------------------------------------------------------------

def _documented():
    """{parameter: row} over every generated table."""
    rows = [row for section in parameter_tables.node_sections() for row in parameter_tables.settings_rows(section)]
    rows += [row for section in parameter_tables.model_sections() for row in parameter_tables.model_rows(section)]
    return {row[0]: row for row in rows}


def _tables_in_pages():
    found = set()
    for page in DOC.glob('*.md'):
        found |= set(re.findall(r'^\s*```\{(settings-table|model-parameters)\}\s+(\S+)', page.read_text(), re.M))
    return found


def test_every_section_has_a_table_in_some_page():
    written = _tables_in_pages()
    wanted = {('settings-table', s) for s in parameter_tables.node_sections()}
    wanted |= {('model-parameters', s) for s in parameter_tables.model_sections()}
    assert not wanted - written, f'sections without a table in doc/: {sorted(wanted - written)}'
    assert not written - wanted, f'tables of sections that do not exist: {sorted(written - wanted)}'


@pytest.mark.ros
def test_the_tables_hold_exactly_what_the_nodes_declare(ros):
    """Declared as the nodes declare them (a real rclpy node), against the generated rows."""
    from msg_bridge.parameters import declare_section, declare_tree

    classes = parameter_tables.settings_classes()
    nodes_yaml = ros_parameters(yaml.safe_load((ROOT / 'config' / 'nodes.yaml').read_text()))
    assert set(classes) == set(nodes_yaml), 'each section of config/nodes.yaml needs a settings class and back'
    rclpy_own = set(ros.list_parameters([], 0).names)
    node_sources = ''.join(path.read_text() for path in (ROOT / 'slip_monitor' / 'nodes').glob('*.py'))
    for section, keys in nodes_yaml.items():
        declare_section(ros, section, classes[section], node_defaults(section))
        # A key outside the settings class is one a node declares by itself, by name (sim_cell_node's
        # initial_joints_deg); any other is a default that nothing reads.
        own = {key: value for key, value in keys.items() if key not in {f.name for f in fields(classes[section])}}
        stray = [key for key in own if f"'{key}'" not in node_sources]
        assert not stray, f'config/nodes.yaml {section}: {stray} are read by no node'
        declare_tree(ros, {section: own}, 'declared by the node itself')
    path = default_params_path()
    declare_tree(ros, ros_parameters(yaml.safe_load(path.read_text()), path), 'model parameter')
    declared = set(ros.list_parameters([], 0).names) - rclpy_own

    documented = _documented()
    assert not declared - set(documented), f'declared, not in any table: {sorted(declared - set(documented))}'
    extra = {name for name in set(documented) - declared if 'not in the file' not in documented[name][1]}
    assert not extra, f'in a table, declared by no node: {sorted(extra)}'
    for section in parameter_tables.model_sections():
        assert not parameter_tables.model_fields_undocumented(section), section


def test_settings_rows_carry_the_declared_default_and_range():
    # One row worked by hand from settings.py and config/nodes.yaml.
    row = dict((r[0], r) for r in parameter_tables.settings_rows('egm_bridge'))['egm_bridge.port']
    assert row == ('egm_bridge.port', '6510', 'integer', '1 <= port <= 65535',
                   'UDP port the controller sends to (its UDPUC Remote Port Number)')


def test_model_rows_carry_the_files_value_and_comment(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text('/**:\n  ros__parameters:\n    friction:\n      # block above mu\n'
                    '      mu: 0.5            # static coefficient\n      contact_radius_c: 0.01\n'
                    '      contact_radius_gamma: 0.3   # gamma\n')
    rows = parameter_tables.model_rows('friction', path)
    assert rows[:3] == [('friction.mu', '0.5', 'block above mu static coefficient'),
                        ('friction.contact_radius_c', '0.01', ''),
                        ('friction.contact_radius_gamma', '0.3', 'gamma')]
    assert rows[3][0] == 'friction.pressure_exponent' and 'not in the file' in rows[3][1]


def _named_parameters(text, sections):
    pattern = r'(?<![\w./-])(' + '|'.join(map(re.escape, sections)) + r')\.([a-z_][a-z0-9_]*(?:\.[a-z_][a-z0-9_]*)*)'
    for match in re.finditer(pattern, text):
        parts = match[2].split('.')
        if any(part in FILE_SUFFIXES for part in parts):
            continue
        yield f'{match[1]}.{match[2]}', text.count('\n', 0, match.start()) + 1


def test_every_parameter_the_pages_name_is_in_a_table():
    documented = set(_documented())
    sections = set(parameter_tables.node_sections()) | set(parameter_tables.model_sections())
    unknown = []
    for page in PAGES:
        # Python blocks name attributes and modules (params.object.mass), not ROS parameters: blanked, lines kept.
        lines = page.read_text().splitlines()
        for start, language, text in code_blocks(page):
            if language == 'python':
                lines[start:start + text.count('\n')] = [''] * text.count('\n')
        for name, line in _named_parameters('\n'.join(lines), sections):
            known = name in documented or any(row.startswith(name + '.') for row in documented)
            if not known and name not in NOT_PARAMETERS:
                unknown.append(f'{page.relative_to(ROOT)}:{line}: {name}')
    assert not unknown, 'parameters named in the pages that no table holds:\n' + '\n'.join(unknown)


# -- the code blocks -------------------------------------------------------------------------------------------

def code_blocks(path):
    """[(line of the opening fence, language, text)] of a Markdown page's fenced blocks, dedented to the fence."""
    blocks, lines, i = [], path.read_text().splitlines(), 0
    while i < len(lines):
        opening = re.match(r'^(\s*)(`{3,})\s*([\w{}-]*)', lines[i])
        if not opening:
            i += 1
            continue
        indent, fence, language = opening.groups()
        start, body = i + 1, []
        i += 1
        while i < len(lines) and not re.match(rf'^\s*{fence}\s*$', lines[i]):
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i].lstrip())
            i += 1
        blocks.append((start, language, '\n'.join(body) + '\n'))
        i += 1
    return blocks


BLOCKS = [pytest.param(page, line, language, text, id=f'{page.relative_to(ROOT)}:{line}')
          for page in PAGES for line, language, text in code_blocks(page) if language in RUN_LANGUAGES]


def test_the_block_parser_reads_fences_and_their_indentation(tmp_path):
    page = tmp_path / 'page.md'
    page.write_text('text\n\n```bash\necho one\n```\n\n1. item\n\n   ```python\n   print(2)\n   ```\n\n'
                    '````\n```{settings-table} monitor\n```\n````\n')
    assert code_blocks(page) == [(3, 'bash', 'echo one\n'), (9, 'python', 'print(2)\n'),
                                 (13, '', '```{settings-table} monitor\n```\n')]


def test_a_block_that_installs_is_recognised():
    assert INSTALLS.search('cd ws\npip install dask\n') and INSTALLS.search('sudo apt-get install -y rviz\n')
    assert not INSTALLS.search('slip-monitor demo --help\necho pip install\n')


@pytest.fixture(scope='module')
def scratch(tmp_path_factory):
    """A folder holding copies of the source tree's folders the blocks read, as their working directory."""
    folder = tmp_path_factory.mktemp('doc_blocks')
    for name in SCRATCH_FOLDERS:
        shutil.copytree(ROOT / name, folder / name, ignore=shutil.ignore_patterns('__pycache__'))
    return folder


@pytest.mark.skipif(bool(INSTALLED), reason='the colcon pass tests the install tree; the blocks run the source '
                    "tree's commands, which the first pass has run")
@pytest.mark.parametrize('page, line, language, text', BLOCKS)
def test_block_runs_or_says_why_not(page, line, language, text, scratch):
    first = text.lstrip().splitlines()[0] if text.strip() else ''
    reason = NOT_RUN.match(first)
    if reason:
        pytest.skip(f'not run: {reason[1]}')
    assert '# not run' not in text, 'a "# not run: REASON" mark goes on the block\'s first line'
    assert not INSTALLS.search(text), 'the block installs packages or changes the machine: mark it "# not run: ..."'
    env = {**os.environ, 'PATH': f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}',
           'MPLBACKEND': 'Agg'}
    command = ['bash', '-e', '-o', 'pipefail', '-c', text] if language != 'python' else [sys.executable, '-c', text]
    result = subprocess.run(command, cwd=scratch, env=env, capture_output=True, text=True, timeout=BLOCK_TIMEOUT)
    assert result.returncode == 0, (f'{page.name}:{line} exited {result.returncode}\n--- stdout\n'
                                    f'{result.stdout[-3000:]}\n--- stderr\n{result.stderr[-3000:]}')


def test_every_not_run_mark_gives_a_reason():
    for page in PAGES:
        for line, _, text in code_blocks(page):
            first = text.lstrip().splitlines()[0] if text.strip() else ''
            if '# not run' in first:
                assert NOT_RUN.match(first), f'{page.name}:{line}: "# not run:" needs a reason'


# -- the layouts -------------------------------------------------------------------------------------------------

def monitor_topics():
    """The topics slip_monitor_node publishes, read from its create_publisher calls (pub(type, topic, depth))."""
    source = (ROOT / 'slip_monitor' / 'nodes' / 'monitor.py').read_text()
    topics = set()
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == 'pub'):
            continue
        topic = node.args[1]
        if isinstance(topic, ast.Constant):
            topics.add(topic.value)
        elif isinstance(topic, ast.JoinedStr):
            for frame in CONTACT_FRAMES:
                topics.add(''.join(part.value if isinstance(part, ast.Constant) else frame for part in topic.values))
    return {MONITOR_NODE + topic[2:] if topic.startswith('~/') else topic for topic in topics}


def test_the_monitor_topics_are_read_from_its_source():
    topics = monitor_topics()
    assert {'/slip_monitor/state', '/slip_monitor/markers', '/slip_monitor/contact_1/wrench',
            '/slip_monitor/contact_2/friction_use', '/slip_monitor/grip_advice', '/diagnostics'} <= topics


def _layout_topics():
    rviz = yaml.safe_load((ROOT / 'layouts' / 'slip_monitor.rviz').read_text())
    rviz_topics = {d['Topic']['Value'] for d in rviz['Visualization Manager']['Displays'] if 'Topic' in d}
    rviz_topics |= {d['Description Topic']['Value'] for d in rviz['Visualization Manager']['Displays']
                    if 'Description Topic' in d}
    plotjuggler = ET.parse(ROOT / 'layouts' / 'slip_monitor.plotjuggler.xml').getroot()
    curves = [curve.get('name') for curve in plotjuggler.iter('curve')]
    foxglove = json.loads((ROOT / 'layouts' / 'slip_monitor.foxglove.json').read_text())
    return rviz_topics, curves, foxglove


def test_the_layouts_name_the_monitors_topics_and_fields():
    topics = monitor_topics() | OTHER_TOPICS
    rviz_topics, curves, foxglove = _layout_topics()
    assert rviz_topics <= topics, f'RViz: unknown topics {sorted(rviz_topics - topics)}'
    advice_joint = node_defaults('monitor')['advice_joint']
    for curve in curves:
        topic, joint, field = curve.rsplit('/', 2)
        assert topic in topics and field in ('position', 'effort'), curve
        expected = STATE_FIELDS if topic == '/slip_monitor/state' else (advice_joint,)
        assert joint in expected, f'PlotJuggler curve {curve}: {joint} is not a field of {topic}'
    panels = foxglove['configById']
    for name, panel in panels.items():
        if name.startswith('3D!'):
            assert set(panel['topics']) <= topics, name
        for path in panel.get('paths', []):
            match = re.fullmatch(r'(/[\w/]+)\.(position|effort)\[(\d+)\]', path['value'])
            assert match and match[1] in topics, path['value']
            if match[1] == '/slip_monitor/state':
                assert STATE_FIELDS[int(match[3])] == path['label'], f'{path["value"]} is not {path["label"]}'
        if 'path' in panel:
            assert panel['path'].split('.')[0] in topics, panel['path']
        if 'topicToRender' in panel:
            assert panel['topicToRender'] in topics, name
