"""``fleet-report``: the common questions about a fleet run, asked of its Parquet tables with DuckDB.

Each question is one SQL query over DIR/logs.parquet and DIR/events.parquet
(doc/fleet.md shows them to copy); the answers are text tables and one PNG.
"""

from dataclasses import dataclass
from pathlib import Path

import duckdb

from slip_monitor.fleet.parts import EVENTS, LOGS, table_path

QUERIES = {
    'top': '''
        SELECT path, robot, cell, peak_q, slip_regions, first_slip_s, time_above_warn_s
        FROM logs WHERE status = 'ok' ORDER BY peak_q DESC, path LIMIT $top''',
    'per_robot': '''
        SELECT coalesce(l.robot, '(none)') AS robot, count(*) AS logs,
               count(*) FILTER (WHERE l.status = 'error') AS failed,
               count(*) FILTER (WHERE l.slip_regions > 0) AS logs_with_slip,
               coalesce(sum(l.slip_regions), 0) AS slip_events, max(l.peak_q) AS peak_q
        FROM logs l GROUP BY 1 ORDER BY 1''',
    'per_day': '''
        SELECT CAST(start_time AS DATE) AS day, coalesce(robot, '(none)') AS robot, count(*) AS slip_events,
               count(DISTINCT log_id) AS logs
        FROM events GROUP BY 1, 2 ORDER BY 1, 2''',
    'histogram': '''
        SELECT least(floor(peak_q / $step), $bins) * $step AS bin_start, count(*) AS logs
        FROM logs WHERE status = 'ok' GROUP BY 1 ORDER BY 1''',
    'errors': '''
        SELECT error_type, count(*) AS logs, min(error) AS example
        FROM logs WHERE status = 'error' GROUP BY 1 ORDER BY 2 DESC, 1''',
}
TITLES = {'top': 'logs by peak Q_i', 'per_robot': 'slip per robot', 'per_day': 'slip events per day and robot',
          'histogram': 'peak Q_i histogram (the last bin holds all above, lost grasps too)',
          'errors': 'logs that could not be analysed'}
# Widest cell of the text tables before it is cut with an ellipsis [characters].
CELL_WIDTH = 60
BAR_WIDTH = 40


@dataclass(frozen=True)
class Answer:
    """One query's answer: title, column names, rows (tuples)."""

    title: str
    columns: tuple
    rows: list


def connect(out):
    """A DuckDB connection with views ``logs`` and ``events`` on DIR's tables; FileNotFoundError without them."""
    con = duckdb.connect()
    for name in (LOGS, EVENTS):
        path = table_path(out, name)
        if not path.is_file():
            raise FileNotFoundError(f'{path}: no such table; run slip-monitor fleet (or --resume it) first')
        con.execute(f"CREATE VIEW {name} AS SELECT * FROM read_parquet('{path.as_posix()}')")
    return con


def answers(out, settings):
    """{query name: Answer} of QUERIES over DIR, with settings (FleetSettings) for the limits and bins."""
    con = connect(out)
    values = {'top': settings.top_logs, 'step': settings.histogram_step,
              'bins': int(round(settings.histogram_top / settings.histogram_step))}
    found = {}
    for name, sql in QUERIES.items():
        wanted = {key: value for key, value in values.items() if f'${key}' in sql}
        result = con.execute(sql, wanted)
        found[name] = Answer(TITLES[name], tuple(d[0] for d in result.description), result.fetchall())
    return found


def _cell(value):
    if isinstance(value, float):
        return f'{value:.3f}'
    text = '' if value is None else str(value)
    return text if len(text) <= CELL_WIDTH else '...' + text[-(CELL_WIDTH - 3):]


def text_table(answer):
    """An Answer as aligned text lines, its title first."""
    cells = [answer.columns] + [tuple(_cell(v) for v in row) for row in answer.rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(answer.columns))]
    lines = [f'## {answer.title}']
    lines += ['  '.join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
    return lines if answer.rows else lines[:1] + ['(none)']


def histogram_lines(answer, step):
    """The histogram Answer as text bars."""
    most = max((count for _, count in answer.rows), default=0)
    lines = [f'## {answer.title}']
    for start, count in answer.rows:
        bar = '#' * max(1, round(BAR_WIDTH * count / most)) if count else ''
        lines.append(f'{start:6.2f} - {start + step:<6.2f} {count:6d} {bar}')
    return lines


def report_text(found, settings):
    """The report's text lines."""
    lines = []
    for name, answer in found.items():
        lines += histogram_lines(answer, settings.histogram_step) if name == 'histogram' else text_table(answer)
        lines.append('')
    return lines


def plot_report(found, settings, path):
    """The histogram of peak Q_i and the slip events per day and robot as one PNG at path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, (hist, days) = plt.subplots(1, 2, figsize=(12, 4.5))
    rows = found['histogram'].rows
    hist.bar([start for start, _ in rows], [count for _, count in rows], width=settings.histogram_step,
             align='edge', edgecolor='black')
    hist.axvline(1.0, color='red', linestyle='--', label='Q_i = 1: slip')
    hist.set_xlabel('peak Q_i of a log')
    hist.set_ylabel('logs')
    hist.set_title('peak Q_i over the fleet')
    hist.legend()
    per_day = found['per_day'].rows
    day_list = sorted({row[0] for row in per_day})
    robots = sorted({row[1] for row in per_day})
    bottom = [0] * len(day_list)
    for robot in robots:
        counts = {row[0]: row[2] for row in per_day if row[1] == robot}
        heights = [counts.get(day, 0) for day in day_list]
        days.bar([str(d) for d in day_list], heights, bottom=bottom, label=robot)
        bottom = [b + h for b, h in zip(bottom, heights)]
    days.set_xlabel('day (UTC)')
    days.set_ylabel('slip events')
    days.set_title('slip events per day and robot')
    if robots:
        days.legend()
    days.tick_params(axis='x', rotation=45)
    fig.tight_layout()
    fig.savefig(Path(path), dpi=100)
    plt.close(fig)
