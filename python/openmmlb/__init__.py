"""openmm-lb: a lattice-Boltzmann fluid (D3Q15), resolved spheres and flexible fibres for OpenMM.

``import openmmlb`` loads the plugin's kernel libraries into OpenMM, so that Contexts on the
Reference and CPU platforms can run :class:`LBFluidForce` with :class:`FibreIntegrator`.
"""

import os as _os
import warnings as _warnings

import openmm as _openmm  # registers OpenMM's platforms first
import openmm.app  # noqa: F401 (Simulation, patched below)

from . import _deprecated, analysis, scenes, units
from . import core as _core
from .core import FibreForces, FibreIntegrator, LBFluidForce
from .fibres import Fibre, FibreBuilder
from .reporters import FibreReporter, FlowFieldReporter, SuspensionStressReporter, readVti, writePdb, writeVti
from .reporters import read_vti, write_pdb, write_vti  # noqa: F401 (deprecated)
from .scenes import couetteCell, couetteCellSize, couetteProfile, fluidBox, tumblingHalfPeriods, tumblingPeriod
from .scenes import couette_profile, fluid_box, tumbling_half_periods, tumbling_period  # noqa: F401 (deprecated)

__version__ = "0.1.0"
__all__ = ["LBFluidForce", "FibreIntegrator", "FibreForces", "FibreBuilder", "Fibre", "fluidBox", "couetteProfile",
           "couetteCell", "couetteCellSize", "tumblingPeriod", "tumblingHalfPeriods", "pluginDirectory", "platformNames", "maxThreads",
           "checkThreadsProperty", "analysis", "scenes", "units", "FibreReporter", "FlowFieldReporter", "SuspensionStressReporter", "writeVti", "readVti",
           "writePdb"]


def pluginDirectory():
    """The folder holding openmm-lb's kernel libraries."""
    # Located from the compiled module, not from __file__ (an editable install puts __file__ in the source tree).
    return _os.path.join(_os.path.dirname(_os.path.abspath(_core._core.__file__)), "plugins")


def _openmm_has(platform):
    return any(_openmm.Platform.getPlatform(i).getName() == platform for i in range(_openmm.Platform.getNumPlatforms()))


_LIBRARIES = (("Reference", "libOpenMMLBReference.so"), ("CPU", "libOpenMMLBCPU.so"), ("OpenCL", "libOpenMMLBOpenCL.so"),
              ("CUDA", "libOpenMMLBCUDA.so"))


def _load_kernels():
    # Each library registers kernels for its own platform only, so the order does not matter. The OpenCL and
    # CUDA kernels are built where their headers were found, and loaded where OpenMM has that platform (an
    # OpenCL runtime is installed; openmm-cuda-12 and an NVIDIA driver are).
    for platform, name in _LIBRARIES:
        path = _os.path.join(pluginDirectory(), name)
        if platform in ("OpenCL", "CUDA") and not _openmm_has(platform):
            continue
        if _os.path.exists(path):
            _openmm.Platform.loadPluginLibrary(path)
        elif name == "libOpenMMLBReference.so":
            raise ImportError("openmm-lb: kernel library %s is missing; reinstall the package" % path)


def platformNames():
    """The OpenMM platforms on which openmm-lb's kernels are loaded here, e.g. ``['Reference', 'CPU', 'OpenCL']``.

    On the OpenCL and CUDA platforms the fluid runs on the device and the spheres' and fibres' passes on the host
    (correct, not yet fast)."""
    names = []
    for platform, library in _LIBRARIES:
        if _openmm_has(platform) and _os.path.exists(_os.path.join(pluginDirectory(), library)):
            names.append(platform)
    return names


_load_kernels()


def maxThreads():
    """The largest CPU ``Threads`` property openmm-lb accepts: 8 times the hardware threads, at least 64."""
    return max(64, 8 * (_os.cpu_count() or 1))


def checkThreadsProperty(value):
    """The CPU platform's ``Threads`` property as an int; a ValueError names a value that is not an integer in
    [1, maxThreads()] (OpenMM would silently take the default for "0", "-1", "abc" or "", and abort on 999999)."""
    text = str(value).strip()
    try:
        threads = int(text)
    except ValueError:
        threads = None
    if threads is None or not 1 <= threads <= maxThreads():
        raise ValueError("FibreIntegrator: the CPU platform's Threads property is %r; it must be an integer from 1 to %d "
                         "(8 times this machine's %d hardware threads, at least 64)" % (value, maxThreads(), _os.cpu_count() or 1))
    return threads


_deprecated.functions(globals(), ("plugin_directory", "max_threads", "check_threads_property"))

# Validate the Threads property of Contexts that run FibreIntegrator before OpenMM sees it (OpenMM makes its
# thread pool before any openmm-lb kernel could refuse it).
_context_init = _openmm.Context.__init__


def _fluids(system):
    return [LBFluidForce.cast(f) for f in system.getForces() if LBFluidForce.isinstance(f)]


def _checked_context_init(self, *args, **kwargs):
    values = list(args) + list(kwargs.values())
    system = next((a for a in values if isinstance(a, _openmm.System)), None)
    fluids = _fluids(system) if system is not None else []
    platform = next((a for a in values if isinstance(a, _openmm.Platform)), None)
    if any(isinstance(a, FibreIntegrator) for a in values) or fluids:
        if platform is not None and platform.getName() not in platformNames():
            raise _openmm.OpenMMException(
                "LBFluidForce: openmm-lb has kernels for the %s platforms here, not %s; create the Context "
                "with openmm.Platform.getPlatformByName('CPU')" % (", ".join(platformNames()), platform.getName()))
        if platform is None and "platform" not in kwargs and len(args) == 2:
            # OpenMM would pick a GPU platform (OpenCL, CUDA) where it is installed, whose bodies' passes still run on the
            # host (slower than the CPU platform's): without a platform named, openmm-lb runs on the CPU one
            args = tuple(args) + (_openmm.Platform.getPlatformByName("CPU"),)
        properties = next((a for a in values if isinstance(a, dict)), None)
        if platform is not None and platform.getName() == "CPU" and properties:
            for key in ("Threads", "CpuThreads"):
                if key in properties:
                    checkThreadsProperty(properties[key])
    if fluids and system.getNumParticles() == 0:
        raise ValueError("LBFluidForce: the System holds the fluid but no particle, and OpenMM needs at least one; add a "
                         "massless particle (system.addParticle(0)), which neither moves nor couples to the fluid")
    _context_init(self, *args, **kwargs)
    integrator = next((a for a in values if isinstance(a, FibreIntegrator)), None)
    if integrator is not None:
        self._openmmlb_integrator = integrator
    for fluid in fluids:
        _warn_outside_stable_region(fluid, integrator)


def _warn_outside_stable_region(fluid, integrator):
    """A warning (not an error) for a scene in the stability map's "wrong" region: the quadratic
    equilibrium at a grid Reynolds number U dx/nu above 3 (docs/stability_map.md)."""
    if fluid.getEquilibrium() != LBFluidForce.Quadratic:
        return
    speed = 0.0
    for axis in range(3):
        if fluid.hasWalls(axis):
            low, high = fluid.getWallVelocities(axis)
            speed = max(speed, max(abs(v) for v in tuple(low) + tuple(high)))
    reynolds = speed * fluid.getSpacing() / fluid.getViscosity()
    if reynolds > 3:
        tau = fluid.getRelaxationTime(integrator.getStepSize()) if integrator is not None else float("nan")
        _warnings.warn("LBFluidForce: the walls move at a grid Reynolds number U dx/nu = %.3g (tau = %.3g) with the quadratic "
                      "equilibrium; the stability map found spurious steady flows above about 3: raise tau (the viscosity) "
                      "or refine the lattice" % (reynolds, tau), RuntimeWarning, stacklevel=3)


_openmm.Context.__init__ = _checked_context_init

# OpenMM's getState evaluates the forces into the Context's force array, which a step running in another
# thread (step() releases the GIL) is using: it waits for that LB step and holds off the next.
_context_get_state = _openmm.Context.getState


def _get_state_between_steps(self, *args, **kwargs):
    integrator = getattr(self, "_openmmlb_integrator", None)
    if integrator is None:
        return _context_get_state(self, *args, **kwargs)
    integrator.beginQuery()
    try:
        return _context_get_state(self, *args, **kwargs)
    finally:
        integrator.endQuery()


_get_state_between_steps.__doc__ = _context_get_state.__doc__
_openmm.Context.getState = _get_state_between_steps


# OpenMM's XML State (Simulation.saveState/loadState) holds positions, velocities and parameters, not
# the fluid's populations nor the spheres' spins: a run restored from it would silently go on with
# another fluid. Refuse, and point to checkpoints, which carry everything.
def _refuse_xml_state(name):
    original = getattr(_openmm.app.Simulation, name)

    def refusing(self, *args, **kwargs):
        if _fluids(self.system):
            raise _openmm.OpenMMException(
                "LBFluidForce: Simulation.%s uses OpenMM's XML State, which does not hold the fluid or the spheres' spins; "
                "use simulation.saveCheckpoint() and loadCheckpoint() (or context.createCheckpoint()/loadCheckpoint()), "
                "which carry them" % name)
        return original(self, *args, **kwargs)

    refusing.__doc__ = original.__doc__
    setattr(_openmm.app.Simulation, name, refusing)


for _name in ("saveState", "loadState"):
    _refuse_xml_state(_name)
