"""The points of a series (f1's stiffnesses, f2's Reynolds numbers, a study's volume fractions and
seeds), run one after another in this process, or as tasks on a Dask cluster: a local one started
for the run (``--workers N``) or a running one (``--scheduler ADDRESS``).

A series module has ``points(name, p)`` -> [(label, point), ...], ``run_point(name, p, point,
platform, threads, out, quiet)`` -> a result dict, and ``summarize(name, p, results, platform)``
with the results in the points' order, so the summary does not depend on where or in which order
the points ran. A point's files go to out/LABEL (on a cluster: the folder as the worker sees it).

Threads: a point on the CPU platform gets ``threads`` if given, else the cores of its node shared
among the task slots on that node (never more threads than cores). A worker lost while it runs a
point is replaced and the point rerun by Dask's scheduler (it allows three lost workers per point:
``distributed.scheduler.allowed-failures``); an exception raised by a point is not retried, it is
the same on every try.
"""

import importlib
import logging
import os
import sys
import time


def usable_cores():
    """The cores this process may run on (its affinity mask, as a batch system sets it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def point_task(module_name, name, p, point, platform, threads, out):
    """One point, run where Dask puts it (quiet: the sweep prints one line across the points). threads:
    a number, or {worker address: threads} for a running cluster, whose nodes the submitter cannot see."""
    if isinstance(threads, dict):
        from distributed import get_worker
        worker = get_worker()
        threads = threads.get(worker.address) or max(1, usable_cores() // max(1, worker.state.nthreads))
    module = importlib.import_module(module_name)
    return module.run_point(name, p, point, platform, threads, out, quiet=True)


class SeriesProgress:
    """One line a point: how many are done, the one that finished, the time gone and left."""

    def __init__(self, name, total, stream=None, quiet=False):
        self.name, self.total, self.stream, self.quiet = name, total, stream or sys.stdout, quiet
        self.start, self.done = time.perf_counter(), 0

    def __call__(self, label):
        self.done += 1
        if self.quiet:
            return
        elapsed = time.perf_counter() - self.start
        left = elapsed / self.done * (self.total - self.done)
        self.stream.write("%s: %d/%d points done (last: %s), %.0f s, about %.0f s left\n"
                          % (self.name, self.done, self.total, label, elapsed, left))
        self.stream.flush()


def local_threads(workers, threads, cores=None):
    """Threads per point for `workers` task slots on this node: `threads` if given, else the cores shared
    among them; an error where they would ask for more threads than the node has cores."""
    cores = cores or usable_cores()
    if workers != int(workers) or workers < 1:
        raise ValueError("--workers %r is not allowed: give a whole number of worker processes, 1 or more" % (workers,))
    if workers > cores:
        raise ValueError("--workers %d is more than this node's %d cores: each point needs at least one" % (workers, cores))
    if threads is None:
        return cores // workers
    if threads * workers > cores:
        raise ValueError("--threads %d with --workers %d asks for %d threads on %d cores: use --threads %d or fewer "
                         "workers" % (threads, workers, threads * workers, cores, cores // workers))
    return threads


def cluster_threads(client):
    """{worker address: threads per point}: each node's cores shared among its workers' task slots."""
    workers = client.scheduler_info(n_workers=-1)["workers"] if _takes_n_workers(client) else client.scheduler_info()["workers"]
    cores = client.run(usable_cores)
    slots = {}
    for info in workers.values():
        slots[info["host"]] = slots.get(info["host"], 0) + info["nthreads"]
    return {address: max(1, cores.get(address, 1) // slots[info["host"]]) for address, info in workers.items()}


def _takes_n_workers(client):
    import inspect
    return "n_workers" in inspect.signature(client.scheduler_info).parameters


def run_points(module, name, p, platform, threads, out, quiet=False, workers=None, scheduler=None, stream=None):
    """The results of the module's points, {label: result} in the points' order."""
    points = module.points(name, p)
    labels = [label for label, _ in points]
    if len(set(labels)) != len(labels):
        raise ValueError("%s: two points of the series have the same label: %r" % (name, labels))
    progress = SeriesProgress(name, len(points), stream, quiet)
    if workers is None and scheduler is None:
        results = {}
        for label, point in points:
            results[label] = module.run_point(name, p, point, platform, threads, os.path.join(out, label), quiet=quiet)
            progress(label)
        return results
    if workers is not None and scheduler is not None:
        raise ValueError("--workers %r and --scheduler %r: give one (a local cluster of N workers, or a running "
                         "cluster's address)" % (workers, scheduler))
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ImportError("--workers and --scheduler run the points on Dask: pip install \"openmmlb[cluster]\"") from None
    cluster = None
    if scheduler is None:
        per_point = local_threads(workers, threads)
        # one task slot per worker process; the point's own threads are the CPU platform's
        cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        client = Client(scheduler)
        per_point = threads if threads is not None else cluster_threads(client)
    try:
        futures = {}
        for label, point in points:
            future = client.submit(point_task, module.__name__, name, p, point, platform, per_point,
                                   os.path.join(out, label), key="%s-%s-%s" % (name, label, os.getpid()), pure=False)
            futures[future] = label
        results = {}
        for future in as_completed(futures):
            label = futures[future]
            results[label] = future.result()
            progress(label)
        return {label: results[label] for label in labels}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
