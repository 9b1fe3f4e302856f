"""One background thread that runs the newest job handed to it; jobs overtaken before they start are dropped.

slip_guard_node retimes each plan here: toppra and the verification take
seconds, and on the executor's thread they would stop the forecasts of the
plan that is running meanwhile. A job that raises is logged and the thread
goes on. The thread is a daemon, so a node stopped mid-job exits at once.
"""

import threading


class LatestWorker:
    """submit(job) queues job() (no arguments), replacing one still waiting; log(text) reports a job's failure."""

    def __init__(self, name, log):
        self._log = log
        self._job = None
        self._closed = False
        self._wake = threading.Condition()
        self._thread = threading.Thread(target=self._serve, name=name, daemon=True)
        self._thread.start()

    def submit(self, job):
        with self._wake:
            self._job = job
            self._wake.notify()

    def close(self):
        """No more jobs: the one waiting is dropped; the one running finishes on its own."""
        with self._wake:
            self._closed, self._job = True, None
            self._wake.notify()

    def _serve(self):
        while True:
            with self._wake:
                self._wake.wait_for(lambda: self._job is not None or self._closed)
                if self._closed:
                    return
                job, self._job = self._job, None
            try:
                job()
            except Exception as err:
                self._log(f'{self._thread.name} failed: {type(err).__name__}: {err}')
