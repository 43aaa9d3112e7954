"""Mutants of the fluid seen only in 3D: the vector lanes of the CPU sweep, the velocity-dependent
part of Guo's forcing, and the wall velocity at edges and corners."""

F3D = "test_fluid_3d.py::"

MUTANTS = {
    "vector lane repeated (CPU)": {
        "why": "the permutations of the odd AA sweep (Lanes::previous/next, both precisions) repeat the lane before the last in their last lane",
        "edits": [("platforms/cpu/sweep/CpuSweep.cpp",
                   "return Index{(first + (int) l)...};",
                   "return Index{(first + (int) l - (l + 1 == sizeof...(l) ? 1 : 0))...};")],
        "first": [F3D + "test_shear_wave_along_z_decays_at_the_lattice_rate",
                  F3D + "test_taylor_green_vortex_decays"]},
    "Guo velocity-dependent terms dropped (both platforms)": {
        "why": "Guo's source without its u-dependent part 3(-u.F) + 9(c.u)(c.F), on the Reference and CPU platforms at once",
        "edits": [("core/include/openmmlb/D3Q15.h",
                   "const T sourceEven = k.prefactor[c]*mulAdd(R(9)*cu, cF, s.uF3);",
                   "const T sourceEven = T{};"),
                  ("core/include/openmmlb/D3Q15.h",
                   "return mulAdd(k.prefactor[0], s.uF3, post); // (1 - 1/(2 tau)) w_0 (-3 u.F)",
                   "return post;")],
        "first": [F3D + "test_guo_forcing_advects_a_shear_wave_with_the_accelerating_stream"]},
    "wall edge velocity summed, not averaged": {
        "why": "links through an edge or corner of the walls see the sum of the walls' velocities, not their mean",
        "edits": [("core/src/BoundaryLinks.cpp", "U[t] /= count[t];", "U[t] /= 1;")],
        "first": [F3D + "test_duct_with_all_walls_sliding_moves_as_one"]},
}
