/*
 * Forces from the host added to OpenMM's force accumulation (in dialect.cc's words): 64-bit fixed point, 2^32 per
 * kJ/mol/nm, x, y and z of the atoms at index, index + padded and index + 2 padded. Each listed atom
 * appears once, so no atomics are needed.
 */
LB_KERNEL void addForces(LB_GLOBAL lb_int64* LB_RESTRICT forces, LB_GLOBAL const int* LB_RESTRICT index, LB_GLOBAL const lb_int64* LB_RESTRICT values,
                        int count, int padded) {
    for (int i = LB_GLOBAL_ID; i < count; i += LB_GLOBAL_SIZE)
        for (int d = 0; d < 3; d++)
            forces[index[i] + d*padded] += values[3*i + d];
}
