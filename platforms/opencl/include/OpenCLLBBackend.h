#ifndef OPENMMLB_OPENCLLBBACKEND_H_
#define OPENMMLB_OPENCLLBBACKEND_H_

#include "CommonLBBackend.h"

namespace OpenMM {
class OpenCLContext;
}

namespace OpenMMLB {

/** The OpenCL backend of the device code (CommonLBBackend): OpenMM's OpenCLContext. */
class OpenCLLBBackend : public CommonLBBackend {
public:
    explicit OpenCLLBBackend(OpenMM::OpenCLContext& cl) : cl(cl) {
    }
    OpenMM::ComputeContext& context() const;
    std::string platformName() const {
        return "OpenCL";
    }
    std::string deviceName() const;
    long long largestBuffer() const;
    long long totalMemory() const;
    OpenMM::ComputeProgram compile(const std::string& source, const std::map<std::string, std::string>& defines) const;
private:
    OpenMM::OpenCLContext& cl;
};

} // namespace OpenMMLB

#endif
