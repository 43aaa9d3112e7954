"""openmm-lb: a lattice-Boltzmann fluid (D3Q15), resolved spheres and flexible fibres for OpenMM.

``import openmmlb`` loads the plugin's kernel libraries into OpenMM, so that Contexts on the
Reference and CPU platforms can run :class:`LBFluidForce` with :class:`FibreIntegrator`.
"""

import os as _os

import openmm as _openmm  # registers OpenMM's platforms first

from . import analysis, scenes, units
from . import core as _core
from .core import FibreForces, FibreIntegrator, LBFluidForce
from .fibres import Fibre, FibreBuilder
from .reporters import FibreReporter, FlowFieldReporter, read_vti, write_pdb, write_vti
from .scenes import couette_profile, fluid_box, tumbling_half_periods, tumbling_period

__version__ = "0.1.0"
__all__ = ["LBFluidForce", "FibreIntegrator", "FibreForces", "FibreBuilder", "Fibre", "fluid_box", "couette_profile", "tumbling_period",
           "tumbling_half_periods", "plugin_directory", "analysis", "scenes", "units", "FibreReporter", "FlowFieldReporter",
           "write_vti", "read_vti", "write_pdb"]


def plugin_directory():
    """The folder holding openmm-lb's kernel libraries."""
    # Located from the compiled module, not from __file__ (an editable install puts __file__ in the source tree).
    return _os.path.join(_os.path.dirname(_os.path.abspath(_core._core.__file__)), "plugins")


def _load_kernels():
    # Each library registers kernels for its own platform only, so the order does not matter.
    for name in ("libOpenMMLBReference.so", "libOpenMMLBCPU.so"):
        path = _os.path.join(plugin_directory(), name)
        if _os.path.exists(path):
            _openmm.Platform.loadPluginLibrary(path)
        elif name == "libOpenMMLBReference.so":
            raise ImportError("openmm-lb: kernel library %s is missing; reinstall the package" % path)


_load_kernels()


def max_threads():
    """The largest CPU ``Threads`` property openmm-lb accepts: 8 times the hardware threads, at least 64."""
    return max(64, 8 * (_os.cpu_count() or 1))


def check_threads_property(value):
    """The CPU platform's ``Threads`` property as an int; a ValueError names a value that is not an integer in
    [1, max_threads()] (OpenMM would silently take the default for "0", "-1", "abc" or "", and abort on 999999)."""
    text = str(value).strip()
    try:
        threads = int(text)
    except ValueError:
        threads = None
    if threads is None or not 1 <= threads <= max_threads():
        raise ValueError("FibreIntegrator: the CPU platform's Threads property is %r; it must be an integer from 1 to %d "
                         "(8 times this machine's %d hardware threads, at least 64)" % (value, max_threads(), _os.cpu_count() or 1))
    return threads


# Validate the Threads property of Contexts that run FibreIntegrator before OpenMM sees it (OpenMM makes its
# thread pool before any openmm-lb kernel could refuse it).
_context_init = _openmm.Context.__init__


def _checked_context_init(self, *args, **kwargs):
    values = list(args) + list(kwargs.values())
    if any(isinstance(a, FibreIntegrator) for a in values):
        platform = next((a for a in values if isinstance(a, _openmm.Platform)), None)
        properties = next((a for a in values if isinstance(a, dict)), None)
        if platform is not None and platform.getName() == "CPU" and properties:
            for key in ("Threads", "CpuThreads"):
                if key in properties:
                    check_threads_property(properties[key])
    _context_init(self, *args, **kwargs)


_openmm.Context.__init__ = _checked_context_init
