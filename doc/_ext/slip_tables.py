"""Sphinx directives for the manual's generated parameter tables (rows: :mod:`parameter_tables`).

````
```{settings-table} monitor
```
```{model-parameters} object
```
````

Every table a directive writes is recorded in the environment, so the build
can name a section of ``config/nodes.yaml`` or of the model's parameter file
that has no table in any page.
"""

from docutils import nodes
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

import parameter_tables

LOGGER = logging.getLogger(__name__)


def _cell(text, literal):
    paragraph = nodes.paragraph()
    paragraph += nodes.literal(text, text) if literal and text else nodes.Text(text)
    return nodes.entry('', paragraph)


def table(header, rows, literal_columns, widths):
    """A docutils table: header and rows of strings; literal_columns are set as code."""
    group = nodes.tgroup(cols=len(header))
    for width in widths:
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    head += nodes.row('', *(_cell(text, False) for text in header))
    body = nodes.tbody()
    for row in rows:
        body += nodes.row('', *(_cell(text, i in literal_columns) for i, text in enumerate(row)))
    group += head
    group += body
    return nodes.table('', group, classes=['parameter-table'])


class _TableDirective(SphinxDirective):
    required_arguments = 1
    has_content = False
    kind = ''

    def run(self):
        section = self.arguments[0]
        try:
            header, rows, literal, widths = self.build(section)
        except KeyError:
            raise self.error(f'{self.name}: no section {section!r}') from None
        _tables(self.env).setdefault(self.env.docname, set()).add((self.kind, section))
        return [table(header, rows, literal, widths)]


class SettingsTable(_TableDirective):
    """``{settings-table} SECTION``: a node's settings (its dataclass and config/nodes.yaml's defaults)."""

    kind = 'settings'

    def build(self, section):
        return parameter_tables.SETTINGS_HEADER, parameter_tables.settings_rows(section), {0, 1}, (22, 12, 8, 14, 44)


class ModelParameters(_TableDirective):
    """``{model-parameters} SECTION``: a section of the model's parameter file, key by key."""

    kind = 'model'

    def build(self, section):
        if section not in parameter_tables.model_sections():
            raise KeyError(section)
        return parameter_tables.MODEL_HEADER, parameter_tables.model_rows(section), {0, 1}, (25, 25, 50)


def _tables(env):
    """{page: {(kind, section)}}: the tables each page writes."""
    if not hasattr(env, 'slip_tables'):
        env.slip_tables = {}
    return env.slip_tables


def _merge(app, env, docnames, other):
    _tables(env).update({name: tables for name, tables in _tables(other).items() if name in docnames})


def _check_coverage(app, env):
    """Warn (an error under -W) about a section that no page gives a table."""
    written = set().union(*_tables(env).values())
    wanted = {('settings', s) for s in parameter_tables.node_sections()}
    wanted |= {('model', s) for s in parameter_tables.model_sections()}
    for kind, section in sorted(wanted - written):
        directive = 'settings-table' if kind == 'settings' else 'model-parameters'
        LOGGER.warning(f'section {section!r} has no table in any page: add ```{{{directive}}} {section}```')


def _purge(app, env, docname):
    _tables(env).pop(docname, None)


def setup(app):
    app.add_directive('settings-table', SettingsTable)
    app.add_directive('model-parameters', ModelParameters)
    app.connect('env-merge-info', _merge)
    app.connect('env-updated', _check_coverage)
    app.connect('env-purge-doc', _purge)
    return {'parallel_read_safe': True, 'parallel_write_safe': True}
