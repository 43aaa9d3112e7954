#include "OpenCLLBBackend.h"
#include "LBKernelSources.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/OpenMMException.h"
#include "openmm/opencl/OpenCLArray.h"
#include <memory>
#include <sstream>
#include <vector>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * A kernel launched with one work item per item (in work groups of 64), which PoCL runs twice as fast as
 * OpenMM's launch of a capped number of work items looping over the items (measured on the sweep).
 */
class OneItemEachKernel : public ComputeKernelImpl {
public:
    OneItemEachKernel(OpenCLContext& cl, cl::Kernel kernel) : cl(cl), kernel(kernel) {
    }
    string getName() const {
        return kernel.getInfo<CL_KERNEL_FUNCTION_NAME>();
    }
    int getMaxBlockSize() const {
        return kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(cl.getDevice());
    }
    void execute(int threads, int blockSize) {
        // the arrays' buffers now (a resize since the argument was set makes a new one)
        for (size_t i = 0; i < arrays.size(); i++)
            if (arrays[i] != NULL)
                kernel.setArg<cl::Buffer>(i, cl.unwrap(*arrays[i]).getDeviceBuffer());
        const int group = 64;
        try {
            cl.getQueue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange((threads + group - 1)/group*group), cl::NDRange(group));
        }
        catch (const cl::Error& error) {
            stringstream msg;
            msg << "LBFluidForce: the OpenCL kernel " << getName() << " could not be launched on " << threads
                << " work items (OpenCL error " << error.err() << ")";
            throw OpenMMException(msg.str());
        }
    }
protected:
    void addArrayArg(ArrayInterface& value) {
        arrays.push_back(&value);
    }
    void addPrimitiveArg(const void* value, int size) {
        kernel.setArg(arrays.size(), size, value);
        arrays.push_back(NULL);
    }
    void addEmptyArg() {
        arrays.push_back(NULL);
    }
    void setArrayArg(int index, ArrayInterface& value) {
        arrays[index] = &value;
    }
    void setPrimitiveArg(int index, const void* value, int size) {
        kernel.setArg(index, size, value);
        arrays[index] = NULL;
    }
private:
    OpenCLContext& cl;
    cl::Kernel kernel;
    vector<ArrayInterface*> arrays;
};

class OneItemEachProgram : public ComputeProgramImpl {
public:
    OneItemEachProgram(OpenCLContext& cl, cl::Program program) : cl(cl), program(program) {
    }
    ComputeKernel createKernel(const string& name) {
        return make_shared<OneItemEachKernel>(cl, cl::Kernel(program, name.c_str()));
    }
private:
    OpenCLContext& cl;
    cl::Program program;
};

}

ComputeContext& OpenCLLBBackend::context() const {
    return cl;
}

string OpenCLLBBackend::deviceName() const {
    return cl.getDevice().getInfo<CL_DEVICE_NAME>();
}

long long OpenCLLBBackend::largestBuffer() const {
    return (long long) cl.getDevice().getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
}

long long OpenCLLBBackend::totalMemory() const {
    return (long long) cl.getDevice().getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
}

ComputeProgram OpenCLLBBackend::compile(const string& source, const map<string, string>& defines) const {
    // empty flags, not OpenMM's default -cl-fast-relaxed-math (the dialect turns contraction off)
    return make_shared<OneItemEachProgram>(cl, cl.createProgram(lbKernelSources::dialect + source, defines, ""));
}
