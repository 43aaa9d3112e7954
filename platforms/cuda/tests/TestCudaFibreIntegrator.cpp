/*
 * The shared bodies of TestFibreIntegrator.h on the CUDA platform, in double precision (their bounds allow
 * for OpenMM's fixed-point force sums, forceResolution in FibreScenes.h). Built wherever the CUDA plugin
 * is; where OpenMM has no CUDA platform (no GPU or driver, as in CI) the harness reports it skipped.
 */
#include "TestFibreIntegrator.h"

void runPlatformTests(Platform& platform) {
}
