"""A series' points on Dask (python -m openmmlb.cases NAME --workers N / --scheduler ADDRESS): the
same summary as a sequential run, to the bit; a lost worker's point rerun; the node's cores shared
among the workers, never oversubscribed; the flags refused where they do not apply."""

import json
import os
import sys
import textwrap

import pytest

from openmmlb import cases
from openmmlb.cases import _sweep

distributed = pytest.importorskip("distributed")  # the "cluster" extra; the README's test command installs it

SMALL = dict(diameter=4.0, box=16, volume_fractions=(0.05, 0.1), seeds=(1, 2), warmup=0.5, strain=0.5, samples=5)


def test_a_series_on_two_workers_gives_the_sequential_summary(tmp_path, capsys):
    p = cases.parameters("viscosity_spheres", **SMALL)
    sequential = cases.run("viscosity_spheres", p, "CPU", threads=2, out=str(tmp_path / "seq"), quiet=True)
    spread = cases.run("viscosity_spheres", p, "CPU", out=str(tmp_path / "dask"), workers=2)
    progress = [line for line in capsys.readouterr().out.splitlines() if "points done" in line]
    assert len(progress) == 4 and progress[-1].startswith("viscosity_spheres: 4/4 points done")
    # the points ran one after another on 2 threads, and on two worker processes of one thread each
    # (2 cores here): the results, keyed by point and summarised in the points' order, are identical
    assert json.dumps(sequential["measured"], sort_keys=True) == json.dumps(spread["measured"], sort_keys=True)
    for label, _ in cases.viscosity.points("viscosity_spheres", p):
        assert os.path.exists(tmp_path / "dask" / label / "stress.csv")
    assert os.path.exists(tmp_path / "dask" / "viscosity.png")
    # and the sweep measured something: 6 and 12 spheres raise the viscosity above the fluid's
    assert 1.0 < spread["measured"]["sphere_phi0.05"]["eta"] < spread["measured"]["sphere_phi0.1"]["eta"]


def test_a_suspension_repeats_to_the_bit_on_any_number_of_threads():
    # the pair repulsion between the spheres is evaluated in one fixed order (OpenMM's CPU kernel for a
    # CustomNonbondedForce changes its sums from run to run on 2 threads: 1e-11 in these velocities)
    import numpy as np
    import openmm as mm
    import openmmlb

    def run(threads):
        system, fluid, integrator = openmmlb.fluidBox((16, 16, 16), tau=1.0, wall_speed=0.016, equilibrium=openmmlb.LBFluidForce.Linear)
        builder = openmmlb.FibreBuilder(system, integrator, fluid)
        builder.addRandomSpheres(12, 4.0, 1.0, seed=1)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
        context.setPositions(builder.getPositions())
        fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, 0.016))
        integrator.step(200)
        return context.getState(getVelocities=True).getVelocities(asNumpy=True)._value

    one = run(1)
    assert np.array_equal(run(2), one) and np.array_equal(run(2), one)


FLAKY = """
    import os

    def points(name, p):
        return [("a", 1), ("b", 2), ("c", 3)]

    def run_point(name, p, point, platform, threads, out, quiet=False):
        marker = os.path.join(p, "died-%d" % point)
        if point == 2 and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)  # the worker process dies while it runs the point
        return dict(point=point, threads=threads, pid=os.getpid())
"""


FAILING = """
    def points(name, p):
        return [("a", 1), ("b", 2)]

    def run_point(name, p, point, platform, threads, out, quiet=False):
        if point == 2:
            raise ValueError("point 2 is unstable")
        return dict(point=point)
"""


def test_a_lost_workers_point_is_rerun_and_the_cores_are_shared(tmp_path, monkeypatch):
    (tmp_path / "flaky_series.py").write_text(textwrap.dedent(FLAKY))
    (tmp_path / "failing_series.py").write_text(textwrap.dedent(FAILING))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path)] + sys.path))
    import failing_series
    import flaky_series
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        results = _sweep.run_points(flaky_series, "flaky", str(tmp_path), "CPU", None, str(tmp_path / "out"), quiet=True,
                                    scheduler=cluster.scheduler_address)
        # a point that raises is not retried: the sweep stops with its error
        with pytest.raises(ValueError, match="point 2 is unstable"):
            _sweep.run_points(failing_series, "failing", None, "CPU", None, str(tmp_path / "out"), quiet=True,
                              scheduler=cluster.scheduler_address)
    assert list(results) == ["a", "b", "c"] and [r["point"] for r in results.values()] == [1, 2, 3]
    assert os.path.exists(tmp_path / "died-2")  # b's first worker died; the rerun gave its result
    # two workers of one task slot on this node: each point gets half its cores (at least one)
    assert all(r["threads"] == max(1, _sweep.usable_cores() // 2) for r in results.values())


def test_threads_per_worker_never_oversubscribe_a_node():
    assert _sweep.local_threads(2, None, cores=2) == 1
    assert _sweep.local_threads(2, None, cores=16) == 8
    assert _sweep.local_threads(4, 4, cores=16) == 4
    with pytest.raises(ValueError, match=r"--threads 2 with --workers 2 asks for 4 threads on 2 cores"):
        _sweep.local_threads(2, 2, cores=2)
    with pytest.raises(ValueError, match=r"--workers 3 is more than this node's 2 cores"):
        _sweep.local_threads(3, None, cores=2)
    with pytest.raises(ValueError, match=r"--workers 0 is not allowed"):
        _sweep.local_threads(0, None, cores=2)


def test_without_dask_the_cases_run_and_the_flags_name_the_extra():
    import subprocess
    code = """
import sys
sys.modules["distributed"] = None  # as if dask were not installed
from openmmlb import cases
p = cases.parameters("viscosity_spheres", diameter=4.0, box=16, volume_fractions=(0.05,), seeds=(1,), warmup=0.1,
                     strain=0.1, samples=2)
summary = cases.run("viscosity_spheres", p, "CPU", out=sys.argv[1], quiet=True)
assert summary["measured"]["sphere_phi0.05"]["eta"] > 1
try:
    cases.run("viscosity_spheres", p, "CPU", out=sys.argv[1], quiet=True, workers=1)
except ImportError as error:
    print(error)
"""
    import tempfile
    with tempfile.TemporaryDirectory() as out:
        result = subprocess.run([sys.executable, "-c", code, out], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert 'pip install "openmmlb[cluster]"' in result.stdout


def test_the_flags_are_refused_where_they_do_not_apply(capsys):
    from openmmlb.cases.__main__ import main
    with pytest.raises(SystemExit):
        main(["couette", "--workers", "2"])
    assert "couette is one run, not a series" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["f1", "--workers", "2", "--scheduler", "tcp://localhost:8786"])
    assert "not both" in capsys.readouterr().err
    with pytest.raises(ValueError, match="one run, not a series"):
        cases.run("couette", workers=2)
    assert {"e1", "e2", "e3", "f1", "f2", "viscosity_spheres", "viscosity_fibres"} <= set(cases.series())
