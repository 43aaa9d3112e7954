#include "CpuLBPlatform.h"
#include "CpuLBFluid.h"
#include <exception>

using namespace OpenMMLB;
using namespace std;

LBFluid* CpuLBPlatform::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const {
    if (single)
        return new CpuLBFluid<float>(grid, parameters, *threads);
    return new CpuLBFluid<double>(grid, parameters, *threads);
}

void CpuLBPlatform::forEachFibre(int count, const function<void(int)>& task) const {
    const int T = threads->getNumThreads();
    if (T == 1 || count < 2) {
        LBPlatform::forEachFibre(count, task);
        return;
    }
    vector<exception_ptr> errors(count);
    threads->run([&](int t) {
        for (int f = t; f < count; f += T) {
            try {
                task(f);
            }
            catch (...) {
                errors[f] = current_exception();
            }
        }
    });
    for (const exception_ptr& error : errors)
        if (error)
            rethrow_exception(error);
}
