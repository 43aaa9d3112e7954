#ifndef OPENMMLB_CUDALBBACKEND_H_
#define OPENMMLB_CUDALBBACKEND_H_

#include "CommonLBBackend.h"

namespace OpenMM {
class CudaContext;
}

namespace OpenMMLB {

/** The CUDA backend of the device code (CommonLBBackend): OpenMM's CudaContext. */
class CudaLBBackend : public CommonLBBackend {
public:
    explicit CudaLBBackend(OpenMM::CudaContext& cu) : cu(cu) {
    }
    OpenMM::ComputeContext& context() const;
    std::string platformName() const {
        return "CUDA";
    }
    std::string deviceName() const;
    long long largestBuffer() const;
    long long totalMemory() const;
    OpenMM::ComputeProgram compile(const std::string& source, const std::map<std::string, std::string>& defines) const;
private:
    OpenMM::CudaContext& cu;
};

} // namespace OpenMMLB

#endif
