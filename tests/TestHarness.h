#ifndef OPENMMLB_TESTHARNESS_H_
#define OPENMMLB_TESTHARNESS_H_

/*
 * Shared main() for the C++ tests: loads OpenMM's plugins and ours, then runs a test header's bodies
 * (runTests) and the runner's own (runPlatformTests) on the runner's platform, OPENMMLB_TEST_PLATFORM.
 * Each platform has a runner per test header: platforms/<platform>/tests/Test<Platform><Header>.cpp.
 */

#include "OpenMMLB.h"
#include "OpenMM.h"
#include "openmm/internal/AssertionUtilities.h"
#include <chrono>
#include <iostream>
#include <string>

/** The test bodies of the header the runner includes (written once, run on every platform). */
void runTests(OpenMM::Platform& platform);
/** Tests of the runner's platform only (e.g. the CPU platform against Reference). */
void runPlatformTests(OpenMM::Platform& platform);

/** Run a test body and print its wall time, so the log shows where the suite's time goes. */
#define TIMED(call) { const auto _t0_ = std::chrono::steady_clock::now(); call; \
    std::cout << #call << ": " << std::chrono::duration<double>(std::chrono::steady_clock::now() - _t0_).count() << " s" << std::endl; }

/** Assert |found - expected| <= tol, absolutely (ASSERT_EQUAL_TOL scales by max(|expected|, 1)). */
#define ASSERT_ABS_TOL(expected, found, tol) {double _e_ = (expected), _f_ = (found); if (!(std::abs(_e_-_f_) <= (tol))) {std::stringstream details; details << "Expected " << _e_ << ", found " << _f_ << " (|difference| " << std::abs(_e_-_f_) << " > " << (tol) << ")"; OpenMM::throwException(__FILE__, __LINE__, details.str());}};

/** Run code that must throw an OpenMMException whose message contains every given fragment. */
#define ASSERT_THROWS_WITH(code, ...) { \
    bool _threw_ = false; std::string _what_; \
    try { code; } catch (const OpenMM::OpenMMException& e) { _threw_ = true; _what_ = e.what(); } \
    if (!_threw_) OpenMM::throwException(__FILE__, __LINE__, "expected an OpenMMException from: " #code); \
    for (const char* _frag_ : {__VA_ARGS__}) \
        if (_what_.find(_frag_) == std::string::npos) \
            OpenMM::throwException(__FILE__, __LINE__, std::string("exception message lacks '") + _frag_ + "': " + _what_); \
}

int main(int argc, char* argv[]) {
    try {
        OpenMM::Platform::loadPluginsFromDirectory(OPENMM_PLUGIN_DIR);
        OpenMM::Platform::loadPluginLibrary(std::string(OPENMMLB_PLUGIN_DIR) + "/libOpenMMLBReference.so");
        OpenMM::Platform::loadPluginLibrary(std::string(OPENMMLB_PLUGIN_DIR) + "/libOpenMMLBCPU.so");
#ifdef OPENMMLB_TEST_OPENCL
        OpenMM::Platform::loadPluginLibrary(std::string(OPENMMLB_PLUGIN_DIR) + "/libOpenMMLBOpenCL.so");
#endif
#ifdef OPENMMLB_TEST_CUDA
        // only where OpenMM has its CUDA platform (an NVIDIA GPU and driver); elsewhere skipped, not passed
        try {
            OpenMM::Platform::getPlatformByName("CUDA");
            OpenMM::Platform::loadPluginLibrary(std::string(OPENMMLB_PLUGIN_DIR) + "/libOpenMMLBCUDA.so");
        }
        catch (const std::exception& e) {
            std::cout << "skipped: no CUDA platform here (" << e.what() << ")" << std::endl;
            return 77;
        }
#endif
        OpenMM::Platform& platform = OpenMM::Platform::getPlatformByName(OPENMMLB_TEST_PLATFORM);
#if defined(OPENMMLB_TEST_OPENCL) || defined(OPENMMLB_TEST_CUDA)
        // the shared bodies hold the fluid to double precision's rounding; float arithmetic is tested on its own
        platform.setPropertyDefaultValue("Precision", "double");
#endif
        runTests(platform);
        runPlatformTests(platform);
    }
    catch (const std::exception& e) {
        std::cout << "exception: " << e.what() << std::endl;
        return 1;
    }
    std::cout << "Done" << std::endl;
    return 0;
}

#endif
