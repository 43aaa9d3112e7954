/*
 * Forces from the host added to OpenMM's force accumulation (OpenCL C): 64-bit fixed point, 2^32 per
 * kJ/mol/nm, x, y and z of the atoms at index, index + padded and index + 2 padded. Each listed atom
 * appears once, so no atomics are needed.
 */
__kernel void addForces(__global long* restrict forces, __global const int* restrict index, __global const long* restrict values,
                        int count, int padded) {
    const int i = get_global_id(0);
    if (i < count)
        for (int d = 0; d < 3; d++)
            forces[index[i] + d*padded] += values[3*i + d];
}
