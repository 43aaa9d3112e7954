/*
 * The dialect the device kernels are written in, one source for OpenCL C and CUDA C++ (put in front of
 * each kernel source by the host). OpenMM's common kernels have a dialect of their own, but its
 * compileProgram adds fast-math options, which would reorder these kernels' sums and let them assume
 * there is no NaN (the stability check must see one): the hosts compile with contraction off instead.
 */
#if defined(__OPENCL_VERSION__)
#pragma OPENCL FP_CONTRACT OFF
#if CALC_IS_DOUBLE || STORE_IS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif
#define KERNEL __kernel
#define GLOBAL __global
#define CONSTANT_ARRAY __constant
#define CONSTANT_ARG __constant
#define RESTRICT restrict
#define DEVICE inline
#define GLOBAL_ID ((int) get_global_id(0))
#define ATOMIC_MIN(p, v) atomic_min(p, v)
typedef long int64;
#else
#define KERNEL extern "C" __global__
#define GLOBAL
#define CONSTANT_ARRAY __constant__
#define CONSTANT_ARG const
#define RESTRICT __restrict__
#define DEVICE __device__ inline
#define GLOBAL_ID ((int) (blockIdx.x*blockDim.x + threadIdx.x))
#define ATOMIC_MIN(p, v) atomicMin(p, v)
typedef long long int64;
#endif
