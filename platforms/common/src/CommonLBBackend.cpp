#include "CommonLBBackend.h"
#include <algorithm>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

void OpenMMLB::reserveArray(const CommonLBBackend& backend, ComputeArray& array, int count, int elementSize, const char* name) {
    if (array.isInitialized() && (int) array.getSize() >= count)
        return;
    const int size = max(max(count, 1024), array.isInitialized() ? 2*(int) array.getSize() : 0);
    if (array.isInitialized())
        array.resize(size);
    else
        array.initialize(backend.context(), size, elementSize, name);
}
