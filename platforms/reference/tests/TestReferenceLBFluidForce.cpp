/* The shared bodies of TestLBFluidForce.h on the Reference platform. */
#include "TestLBFluidForce.h"

void runPlatformTests(OpenMM::Platform& platform) {
}
