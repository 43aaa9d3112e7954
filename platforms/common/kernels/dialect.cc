/*
 * The dialect the device kernels are written in, one source for OpenCL C and CUDA C++ (put in front of
 * each kernel source by the host). OpenMM's common kernels have a dialect of their own, but its
 * compileProgram adds fast-math options, which would reorder these kernels' sums and let them assume
 * there is no NaN (the stability check must see one): the hosts compile with contraction off instead.
 * The names begin with LB_ so that they cannot meet a backend's own. Each kernel loops over its items
 * from LB_GLOBAL_ID in steps of LB_GLOBAL_SIZE, so that a launch may give fewer work items than items;
 * a kernel of work groups (LB_LOCAL memory, LB_BARRIER) loops over its groups' items from LB_GROUP_ID in
 * steps of LB_NUM_GROUPS, every item of a group reaching every barrier.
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
#define LB_LOCAL __local
#define LB_BARRIER barrier(CLK_LOCAL_MEM_FENCE | CLK_GLOBAL_MEM_FENCE)
#define LB_LOCAL_ID ((int) get_local_id(0))
#define LB_GROUP_ID ((int) get_group_id(0))
#define LB_NUM_GROUPS ((int) get_num_groups(0))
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
#define LB_LOCAL __shared__
#define LB_BARRIER __syncthreads()
#define LB_LOCAL_ID ((int) threadIdx.x)
#define LB_GROUP_ID ((int) blockIdx.x)
#define LB_NUM_GROUPS ((int) gridDim.x)
typedef long long lb_int64;
#endif
