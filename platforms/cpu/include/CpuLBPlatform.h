#ifndef OPENMMLB_CPULBPLATFORM_H_
#define OPENMMLB_CPULBPLATFORM_H_

/*
 * The CPU platform's side of the seam (PlatformSeam.h): the Reference platform's, with its hot parts
 * replaced: the vectorised, threaded fluid (CpuLBFluid) and the fibres in parallel, both on the
 * Context's WorkerPool.
 */

#include "ReferenceLBPlatform.h"
#include "openmmlb/WorkerPool.h"
#include <memory>

namespace OpenMMLB {

class CpuLBPlatform : public ReferenceLBPlatform {
public:
    explicit CpuLBPlatform(std::shared_ptr<WorkerPool> threads) : threads(threads) {
    }
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const;
    /** Fibres in turn, one thread each; an error (an unstable fibre) is rethrown after all have finished. */
    void forEachFibre(int count, const std::function<void(int)>& task) const;
private:
    std::shared_ptr<WorkerPool> threads; // the Context's, shared by its two kernels
};

} // namespace OpenMMLB

#endif
