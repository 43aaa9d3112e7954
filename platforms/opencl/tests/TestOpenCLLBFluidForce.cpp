/* The shared bodies of TestLBFluidForce.h and the device tests of TestDeviceLBFluidForce.h on the OpenCL platform. */
#include "TestDeviceLBFluidForce.h"

void runPlatformTests(Platform& platform) {
    runDeviceTests(platform);
}
