/*
 * The shared bodies of TestFibreIntegrator.h on the OpenCL platform (PoCL in CI), in double precision:
 * the bodies' dynamics in the core on the host, the fluid and the sphere links on the device, the
 * bending, torsion and wall forces from OpenMM's OpenCL kernels, whose 64-bit fixed-point sums the
 * bodies' bounds allow for (forceResolution in FibreScenes.h). Moving fibres and spheres against the
 * Reference platform: tests/python/test_opencl.py.
 */
#include "TestFibreIntegrator.h"

void runPlatformTests(Platform& platform) {
}
