/* The shared bodies of TestFibreIntegrator.h on the Reference platform. */
#include "TestFibreIntegrator.h"

void runPlatformTests(OpenMM::Platform& platform) {
}
