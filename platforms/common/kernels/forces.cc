/*
 * Forces from the host added to OpenMM's force accumulation (in dialect.cc's words): 64-bit fixed point, 2^32 per
 * kJ/mol/nm, x, y and z of the atoms at index, index + padded and index + 2 padded. Each listed atom
 * appears once, so no atomics are needed.
 */
KERNEL void addForces(GLOBAL int64* RESTRICT forces, GLOBAL const int* RESTRICT index, GLOBAL const int64* RESTRICT values,
                        int count, int padded) {
    const int i = GLOBAL_ID;
    if (i < count)
        for (int d = 0; d < 3; d++)
            forces[index[i] + d*padded] += values[3*i + d];
}
