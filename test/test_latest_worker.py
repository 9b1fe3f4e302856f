"""LatestWorker: the newest job runs, jobs overtaken while waiting are dropped, a failing job is logged."""

import threading
import time

from slip_monitor.nodes.latest_worker import LatestWorker

WAIT = 5.0  # [s] for a thread to get there


def blocking(ran, name):
    """A job that says it started and runs until released: (job, started, release)."""
    started, release = threading.Event(), threading.Event()

    def job():
        started.set()
        release.wait(WAIT)
        ran.append(name)
    return job, started, release


def busy_worker(ran):
    """A worker running a blocking job: (worker, release)."""
    worker = LatestWorker('test', print)
    first, started, release = blocking(ran, 'first')
    worker.submit(first)
    assert started.wait(WAIT)
    return worker, release


def test_a_job_overtaken_while_waiting_is_dropped():
    ran = []
    worker, release = busy_worker(ran)
    done = threading.Event()
    worker.submit(lambda: ran.append('second'))
    worker.submit(lambda: (ran.append('third'), done.set()))
    release.set()
    assert done.wait(WAIT)
    assert ran == ['first', 'third']
    worker.close()


def test_a_failing_job_is_logged_and_the_next_one_runs():
    logged, finished = [], threading.Event()
    worker = LatestWorker('retiming', logged.append)

    def failing():
        raise ValueError('bad plan')
    worker.submit(failing)
    deadline = time.monotonic() + WAIT
    while not logged and time.monotonic() < deadline:
        time.sleep(0.01)
    worker.submit(finished.set)
    assert finished.wait(WAIT)
    assert logged == ['retiming failed: ValueError: bad plan']
    worker.close()


def test_close_drops_the_waiting_job_and_ends_the_thread_after_the_running_one():
    ran = []
    worker, release = busy_worker(ran)
    worker.submit(lambda: ran.append('waiting'))
    worker.close()
    release.set()
    worker._thread.join(WAIT)
    assert not worker._thread.is_alive()
    assert ran == ['first']
