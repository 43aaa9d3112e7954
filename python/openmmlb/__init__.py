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
