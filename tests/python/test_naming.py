"""One naming style, OpenMM's camelCase: the package's public functions and methods are camelCase, and
each old snake_case name still works for one release with a DeprecationWarning naming the new one."""

import inspect
import re
import sys
import warnings

import openmm as mm
import pytest

import openmmlb
from openmmlb import analysis, fibres, reporters, scenes, units

CAMEL = re.compile(r"^[a-z][a-zA-Z0-9]*$")
MODULES = [openmmlb, analysis, fibres, reporters, scenes, units]
CLASSES = [openmmlb.FibreBuilder, openmmlb.Fibre, openmmlb.FibreReporter, openmmlb.FlowFieldReporter]


def public_callables():
    for module in MODULES:
        for name, value in vars(module).items():
            if not name.startswith("_") and inspect.isfunction(value) and value.__module__.startswith("openmmlb"):
                yield module, name, value
    for cls in CLASSES:
        for name, value in vars(cls).items():
            if not name.startswith("_") and inspect.isfunction(value):
                yield cls, name, value


def deprecated():
    return [(owner, name, value) for owner, name, value in public_callables() if hasattr(value, "deprecated_for")]


def test_public_names_are_camel_case_or_deprecated_aliases():
    offending = ["%s.%s" % (owner.__name__, name) for owner, name, value in public_callables()
                 if not CAMEL.match(name) and not hasattr(value, "deprecated_for")]
    assert offending == []
    assert all(CAMEL.match(name) for name in openmmlb.__all__ if name[0].islower())


def test_every_old_name_forwards_to_the_new_one_and_warns(monkeypatch):
    aliases = deprecated()
    olds = {name for _, name, _ in aliases}
    for old in ("fluid_box", "couette_profile", "tumbling_period", "write_vti", "read_vti", "write_pdb", "add_fibre",
                "add_sphere", "get_positions", "period_from_displacement", "plugin_directory", "orbit_class"):
        assert old in olds
    for owner, old, alias in aliases:
        new = alias.deprecated_for
        assert new == re.sub(r"_([a-z])", lambda m: m.group(1).upper(), old) and hasattr(owner, new)
        calls = []
        if not inspect.isclass(owner):
            owner = sys.modules[alias.__module__]  # openmmlb re-exports the aliases of scenes and reporters
        monkeypatch.setattr(owner, new, lambda *args, **kwargs: calls.append((args, kwargs)) or "result")
        with pytest.warns(DeprecationWarning, match=r"%s is deprecated.*use .*%s" % (old, new)):
            if inspect.isclass(owner):
                assert getattr(owner.__new__(owner), old)(1, key=2) == "result"
            else:
                assert getattr(owner, old)(1, key=2) == "result"
        assert calls and calls[0][0][-1] == 1 and calls[0][1] == {"key": 2}
        monkeypatch.undo()


def test_old_names_give_what_the_new_ones_give():
    with pytest.warns(DeprecationWarning, match="use fluidBox"):
        system, fluid, integrator = openmmlb.fluid_box((6, 4, 4), tau=1.0, wall_speed=0.01)
    assert list(fluid.getGridSize()) == [6, 4, 4]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = openmmlb.couetteProfile(fluid, 0.01)
    with pytest.warns(DeprecationWarning, match="use couetteProfile"):
        assert (openmmlb.couette_profile(fluid, 0.01) == new).all()
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    with pytest.warns(DeprecationWarning, match="FibreBuilder.addSphere"):
        builder.add_sphere((3.0, 2.0, 2.0), 1.5, 1.0)
    with pytest.warns(DeprecationWarning, match="FibreBuilder.getPositions"):
        assert len(builder.get_positions()) == len(builder.getPositions()) == 1
    with pytest.warns(DeprecationWarning, match="use maxThreads"):
        assert openmmlb.max_threads() == openmmlb.maxThreads()
    assert isinstance(mm.Platform.getPlatformByName("Reference"), mm.Platform)
