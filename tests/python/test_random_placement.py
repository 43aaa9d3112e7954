"""Suspensions placed for you: FibreBuilder.addRandomFibres and addRandomSpheres keep every body apart
and off the walls, are isotropic, repeat with their seed and say when a count does not fit."""

import itertools

import numpy as np
import openmm as mm
import pytest

import openmmlb


def builder_in_box(n, walls=True, dx=1.0):
    system, fluid, integrator = openmmlb.fluidBox((n, n, n), spacing=dx, tau=1.0, wall_speed=0.01 if walls else None)
    return system, fluid, integrator, openmmlb.FibreBuilder(system, integrator, fluid)


def sphere_centres(builder):
    particles = sorted(builder._radius)
    return np.array([builder.positions[p] for p in particles]), np.array([builder._radius[p] for p in particles]), particles


def test_random_fibres_and_spheres_keep_the_gap_between_bodies_and_from_the_walls():
    n, D, gap = 40, 4.0, 1.5
    system, fluid, integrator, builder = builder_in_box(n)
    fibres = builder.addRandomFibres(25, 3, D, 1.0, 37.5, seed=7, gap=gap)
    spheres = builder.addRandomSpheres(10, 5.0, 1.0, seed=8, gap=gap)
    assert len(fibres) == 25 and len(spheres) == 10
    centres, radii, particles = sphere_centres(builder)
    body = {}
    for index, fibre in enumerate(fibres):
        for p in fibre.particles:
            body[p] = index
        chain = np.array([builder.positions[p] for p in fibre.particles])
        assert np.allclose(np.linalg.norm(np.diff(chain, axis=0), axis=1), D, rtol=1e-12)  # touching, straight
        assert np.allclose(np.cross(chain[1] - chain[0], chain[2] - chain[0]), 0, atol=1e-9)
    for p in spheres:
        body[p] = 100 + p
    box = n * fluid.getSpacing()
    for (i, a), (j, b) in itertools.combinations(enumerate(particles), 2):
        if body[a] == body[b]:
            continue
        d = centres[i] - centres[j]
        d[1:] -= box * np.round(d[1:] / box)  # y and z periodic
        assert np.linalg.norm(d) >= radii[i] + radii[j] + gap - 1e-9
    # walls on x at 0 and n dx: every surface at least the gap away
    assert np.all(centres[:, 0] - radii >= gap - 1e-9)
    assert np.all(box - centres[:, 0] - radii >= gap - 1e-9)


def test_the_same_seed_places_the_same_suspension():
    placed = []
    for seed in (3, 3, 4):
        _, _, _, builder = builder_in_box(30)
        builder.addRandomFibres(8, 2, 3.0, 1.0, 37.5, seed=seed)
        placed.append(sphere_centres(builder)[0])
    assert np.array_equal(placed[0], placed[1])
    assert not np.allclose(placed[0], placed[2])


def test_fibre_axes_are_isotropic():
    # for axes uniform on the sphere, <d_a^2> = 1/3 and <|d_a|> = 1/2 along each axis a (standard errors
    # 0.298/sqrt(N) and 0.289/sqrt(N)); a generator uniform in the polar angle gives <d_z^2> = 1/2
    N = 600
    _, _, _, builder = builder_in_box(120, walls=False)
    fibres = builder.addRandomFibres(N, 2, 1.0, 1.0, 37.5, seed=11, gap=0.0)
    axes = np.array([np.subtract(builder.positions[f.particles[1]], builder.positions[f.particles[0]]) for f in fibres])
    assert np.allclose(np.linalg.norm(axes, axis=1), 1.0)
    tolerance = 4 * 0.3 / np.sqrt(N)
    assert np.all(np.abs(np.mean(axes ** 2, axis=0) - 1 / 3) < tolerance)
    assert np.all(np.abs(np.mean(np.abs(axes), axis=0) - 1 / 2) < tolerance)


def test_given_direction_and_region_are_kept():
    _, _, _, builder = builder_in_box(40)
    region = ((10.0, 30.0), (0.0, 20.0), (5.0, 35.0))
    fibres = builder.addRandomFibres(6, 3, 2.0, 1.0, 37.5, seed=2, region=region, direction=(0, 1, 1))
    centres, radii, _ = sphere_centres(builder)
    for axis, (lo, hi) in enumerate(region):
        assert np.all(centres[:, axis] - radii >= lo - 1e-9) and np.all(centres[:, axis] + radii <= hi + 1e-9)
    for fibre in fibres:
        axis = np.subtract(builder.positions[fibre.particles[-1]], builder.positions[fibre.particles[0]])
        assert np.allclose(axis / np.linalg.norm(axis), np.array([0, 1, 1]) / np.sqrt(2))


def test_a_count_that_does_not_fit_names_the_volume_fractions():
    _, _, _, builder = builder_in_box(20)
    # 200 spheres of D = 6 in 20^3 would be a volume fraction of 2.83: far beyond random close packing
    with pytest.raises(ValueError, match=r"volume fraction asked for is 2\.82\d\d, reached 0\.\d+"):
        builder.addRandomSpheres(200, 6.0, 1.0, seed=1, attempts=200)
    with pytest.raises(ValueError, match="count = -1"):
        builder.addRandomSpheres(-1, 6.0, 1.0, seed=1)


def test_a_random_suspension_steps(platform):
    # the placement passes the platform's own overlap check, and the bodies move
    system, fluid, integrator, builder = builder_in_box(24)
    builder.addRandomFibres(4, 3, 4.0, 1.0, 37.5, seed=5)
    builder.addRandomSpheres(3, 4.0, 1.0, seed=6)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    integrator.step(5)
    moved = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    assert np.all(np.isfinite(moved)) and not np.allclose(moved, np.array(builder.positions))
