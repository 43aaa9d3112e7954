/*
 * The shared bodies of TestLBFluidForce.h and the device tests of TestDeviceLBFluidForce.h on the CUDA
 * platform. Built wherever the CUDA plugin is; where OpenMM has no CUDA platform (no GPU or driver, as in
 * CI) the harness reports the test skipped (exit code 77).
 */
#include "TestDeviceLBFluidForce.h"

void runPlatformTests(Platform& platform) {
    runDeviceTests(platform);
}
