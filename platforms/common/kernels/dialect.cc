/*
 * The dialect the device kernels are written in, one source for OpenCL C and CUDA C++ (put in front of
 * each kernel source by the host). OpenMM's common kernels have a dialect of their own, but its
 * compileProgram adds fast-math options, which would reorder these kernels' sums and let them assume
 * there is no NaN (the stability check must see one): the hosts compile with contraction off instead.
 * The names begin with LB_ so that they cannot meet a backend's own. Each kernel loops over its items
 * from LB_GLOBAL_ID in steps of LB_GLOBAL_SIZE, so that a launch may give fewer work items than items.
 */
#if defined(__OPENCL_VERSION__)
#pragma OPENCL FP_CONTRACT OFF
#if CALC_IS_DOUBLE || STORE_IS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif
#define LB_KERNEL __kernel
#define LB_GLOBAL __global
#define LB_CONSTANT_ARRAY __constant
#define LB_CONSTANT_ARG __constant
#define LB_RESTRICT restrict
#define LB_DEVICE inline
#define LB_GLOBAL_ID ((int) get_global_id(0))
#define LB_GLOBAL_SIZE ((int) get_global_size(0))
#define LB_ATOMIC_MIN(p, v) atomic_min(p, v)
typedef long lb_int64;
#else
#define LB_KERNEL extern "C" __global__
#define LB_GLOBAL
#define LB_CONSTANT_ARRAY __constant__
#define LB_CONSTANT_ARG const
#define LB_RESTRICT __restrict__
#define LB_DEVICE __device__ inline
#define LB_GLOBAL_ID ((int) (blockIdx.x*blockDim.x + threadIdx.x))
#define LB_GLOBAL_SIZE ((int) (blockDim.x*gridDim.x))
#define LB_ATOMIC_MIN(p, v) atomicMin(p, v)
typedef long long lb_int64;
#endif
