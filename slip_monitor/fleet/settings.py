"""Settings of ``slip-monitor fleet`` and ``fleet-report`` (the ``fleet`` section of config/nodes.yaml)."""

from dataclasses import dataclass

from slip_monitor.settings import _validate, node_defaults, setting


@dataclass(frozen=True)
class FleetSettings:
    """The ``fleet`` section: what a fleet run counts, how much one log may hold, how work is cut into tasks."""

    warn_quality: float = setting('Q_i above which a log\'s time is counted in time_above_warn_s (as '
                                  'monitor.warn_quality)', 0.0, 1.0, lo_open=True)
    max_samples: int = setting('most samples (bag messages, CSV lines) and model grid points of one log; a '
                               'longer log is a row with its error, so a worker\'s memory stays bounded', 10,
                               10 ** 9)
    logs_per_task: int = setting('logs one Dask task analyses in turn and stores together: more per task '
                                 'spreads the scheduling and storing cost over more analysis time; a killed '
                                 'task\'s logs are all analysed again', 1, 10000)
    top_logs: int = setting('rows of fleet-report\'s table of logs by peak Q_i', 1, 10000)
    histogram_step: float = setting('bin width of fleet-report\'s peak Q_i histogram', 0.0, 10.0, lo_open=True)
    histogram_top: float = setting('peak Q_i at which the histogram\'s last bin starts (it holds all above, '
                                   'and the lost grasps)', 0.0, 1e3, lo_open=True)

    def __post_init__(self):
        _validate(self, 'fleet')

    @classmethod
    def defaults(cls):
        """The package's defaults from config/nodes.yaml."""
        return cls(**node_defaults('fleet'))
