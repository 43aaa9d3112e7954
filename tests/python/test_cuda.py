"""The CUDA platform: built and linked from the device code the OpenCL platform shares (platforms/common); run only
where OpenMM has its CUDA platform (an NVIDIA GPU and driver), which CI has not."""

import os
import shutil
import subprocess

import openmm as mm
import openmm.version
import pytest

import openmmlb


def test_the_cuda_kernels_are_built_and_linked_where_cuda_is_found():
    """Where the CUDA toolkit and OpenMM's CUDA library (openmm-cuda-12) are installed, as in CI (which has no
    GPU), the CUDA plugin is built from the same device code and linked with every symbol resolved
    (-Wl,--no-undefined) against libOpenMMCUDA and CUDA's driver library; it is loaded only where OpenMM has its
    CUDA platform (an NVIDIA GPU and driver)."""
    toolkit = shutil.which("nvcc") or os.path.exists("/usr/local/cuda/include/cuda.h")
    openmm_cuda = os.path.join(mm.version.openmm_library_path, "plugins", "libOpenMMCUDA.so")
    if not (toolkit and os.path.exists(openmm_cuda)):
        pytest.skip("no CUDA toolkit or no openmm-cuda-12 here")
    plugin = os.path.join(openmmlb.pluginDirectory(), "libOpenMMLBCUDA.so")
    assert os.path.exists(plugin), "the build found CUDA but made no %s" % plugin
    needed = subprocess.run(["readelf", "-d", plugin], capture_output=True, text=True, check=True).stdout
    for library in ("libOpenMMCUDA.so", "libcuda.so.1", "libOpenMMLB.so"):
        assert "[%s]" % library in needed
    assert ("CUDA" in openmmlb.platformNames()) == any(
        mm.Platform.getPlatform(i).getName() == "CUDA" for i in range(mm.Platform.getNumPlatforms()))
