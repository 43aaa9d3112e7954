// The in-place memory bandwidth of an OpenCL device, the roofline of the AA sweep on it: a[i] = s a[i] + t
// over a buffer of doubles (one read and one write of 8 bytes per element), timed by OpenCL's events,
// median of the repeats. Prints one JSON line: {"device": ..., "bandwidth_GBs": ...}.
//   g++ -O2 -o device_bandwidth device_bandwidth.cpp -lOpenCL && ./device_bandwidth [MiB] [repeats] [device index]
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

static void check(cl_int status, const char* what) {
    if (status != CL_SUCCESS) {
        fprintf(stderr, "device_bandwidth: %s failed (OpenCL error %d)\n", what, status);
        exit(1);
    }
}

int main(int argc, char* argv[]) {
    const size_t mib = argc > 1 ? atol(argv[1]) : 1024;
    const int repeats = argc > 2 ? atoi(argv[2]) : 10, index = argc > 3 ? atoi(argv[3]) : 0;
    cl_uint numPlatforms = 0;
    check(clGetPlatformIDs(0, NULL, &numPlatforms), "clGetPlatformIDs");
    std::vector<cl_platform_id> platforms(numPlatforms);
    check(clGetPlatformIDs(numPlatforms, platforms.data(), NULL), "clGetPlatformIDs");
    std::vector<cl_device_id> devices;
    for (cl_platform_id platform : platforms) {
        cl_uint n = 0;
        if (clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 0, NULL, &n) != CL_SUCCESS)
            continue;
        std::vector<cl_device_id> found(n);
        clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, n, found.data(), NULL);
        devices.insert(devices.end(), found.begin(), found.end());
    }
    if (index < 0 || index >= (int) devices.size()) {
        fprintf(stderr, "device_bandwidth: device index %d, but %zu OpenCL devices are present\n", index, devices.size());
        return 1;
    }
    cl_device_id device = devices[index];
    char name[256] = {0};
    clGetDeviceInfo(device, CL_DEVICE_NAME, sizeof(name)-1, name, NULL);
    cl_int status;
    cl_context context = clCreateContext(NULL, 1, &device, NULL, NULL, &status);
    check(status, "clCreateContext");
    cl_command_queue queue = clCreateCommandQueue(context, device, CL_QUEUE_PROFILING_ENABLE, &status);
    check(status, "clCreateCommandQueue");
    const char* source =
        "#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n"
        "__kernel void scale(__global double* a, double s, double t, long n) {\n"
        "    const long i = get_global_id(0);\n"
        "    if (i < n) a[i] = s*a[i] + t;\n"
        "}\n";
    cl_program program = clCreateProgramWithSource(context, 1, &source, NULL, &status);
    check(status, "clCreateProgramWithSource");
    check(clBuildProgram(program, 1, &device, "", NULL, NULL), "clBuildProgram");
    cl_kernel kernel = clCreateKernel(program, "scale", &status);
    check(status, "clCreateKernel");
    const cl_long n = (cl_long) (mib << 20)/8;
    cl_mem buffer = clCreateBuffer(context, CL_MEM_READ_WRITE, n*8, NULL, &status);
    check(status, "clCreateBuffer");
    const double zero = 0.0, s = 0.999999, t = 1e-9;
    check(clEnqueueFillBuffer(queue, buffer, &zero, sizeof(zero), 0, n*8, 0, NULL, NULL), "clEnqueueFillBuffer");
    clSetKernelArg(kernel, 0, sizeof(buffer), &buffer);
    clSetKernelArg(kernel, 1, sizeof(s), &s);
    clSetKernelArg(kernel, 2, sizeof(t), &t);
    clSetKernelArg(kernel, 3, sizeof(n), &n);
    const size_t group = 256, global = (n + group - 1)/group*group;
    std::vector<double> rates;
    for (int r = 0; r <= repeats; r++) {
        cl_event event;
        check(clEnqueueNDRangeKernel(queue, kernel, 1, NULL, &global, &group, 0, NULL, &event), "clEnqueueNDRangeKernel");
        clWaitForEvents(1, &event);
        cl_ulong start, end;
        clGetEventProfilingInfo(event, CL_PROFILING_COMMAND_START, sizeof(start), &start, NULL);
        clGetEventProfilingInfo(event, CL_PROFILING_COMMAND_END, sizeof(end), &end, NULL);
        clReleaseEvent(event);
        if (r > 0) // the first is a warm-up
            rates.push_back(2.0*8*n/(double) (end - start)); // bytes per ns = GB/s
    }
    std::sort(rates.begin(), rates.end());
    printf("{\"device\": \"%s\", \"bytes\": %lld, \"bandwidth_GBs\": %.2f, \"min_GBs\": %.2f, \"max_GBs\": %.2f}\n", name,
           (long long) n*8, rates[rates.size()/2], rates.front(), rates.back());
    return 0;
}
