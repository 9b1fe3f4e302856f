"""The monitor's /diagnostics status of P(slip) (slip_monitor.model.probability), ROS-free."""


class ProbabilityReport:
    """Latest and largest-since-last-report P(slip) of both contacts.

    :param warn_probability: P(slip) at or above which the status is WARN.
    """

    def __init__(self, warn_probability):
        self.warn_probability = warn_probability
        self.latest = None
        self._largest = 0.0

    def update(self, chance):
        """Take one sample's (2,) P(slip)."""
        self.latest = [float(p) for p in chance]
        self._largest = max(self._largest, *self.latest)

    def report(self, uncertainty):
        """(level, message, values): 'WARN' when P(slip) reached warn_probability since the last report, else 'OK'."""
        known = ', '.join(f'{g.name} ({g.source}, {g.date})' for g in uncertainty.groups) or 'none'
        if self.latest is None:
            return 'OK', 'no estimate yet', {'uncertainty': known}
        values = {'slip_probability_1': self.latest[0], 'slip_probability_2': self.latest[1],
                  'max_slip_probability_since_last_report': self._largest,
                  'warn_probability': self.warn_probability, 'uncertainty': known}
        what = 'P(slip)' if uncertainty.known else 'P(slip) (no uncertainty known: the slip flag)'
        level = 'WARN' if self._largest >= self.warn_probability else 'OK'
        message = f'{what} up to {self._largest:.3g}' + (f' >= {self.warn_probability:g}' if level == 'WARN' else '')
        self._largest = max(self.latest)
        return level, message, values
