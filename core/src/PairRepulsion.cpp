/* Eq. 18 between spheres, in a fixed order (see PairRepulsion.h). */

#include "openmmlb/PairRepulsion.h"
#include "FibreForces.h"
#include "openmm/CustomNonbondedForce.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

bool PairRepulsion::matches(const CustomNonbondedForce& force) {
    if (force.getEnergyFunction() != FibreForces::repulsionEnergy() || force.getNumPerParticleParameters() != 2 ||
            force.getPerParticleParameterName(0) != "radius" || force.getPerParticleParameterName(1) != "on")
        return false;
    if (force.getUseSwitchingFunction() || force.getUseLongRangeCorrection() || force.getNumInteractionGroups() != 0 ||
            force.getNumComputedValues() != 0 || force.getNumEnergyParameterDerivatives() != 0 || force.getNumTabulatedFunctions() != 0)
        return false;
    const CustomNonbondedForce::NonbondedMethod method = force.getNonbondedMethod();
    return method == CustomNonbondedForce::NoCutoff || method == CustomNonbondedForce::CutoffNonPeriodic ||
           method == CustomNonbondedForce::CutoffPeriodic;
}

PairRepulsion::PairRepulsion(const CustomNonbondedForce& force) :
        method(force.getNonbondedMethod()), cutoff(force.getCutoffDistance()) {
    const int n = force.getNumParticles();
    radius.resize(n);
    on.resize(n);
    exclusions.resize(n);
    vector<double> parameters;
    for (int i = 0; i < n; i++) {
        force.getParticleParameters(i, parameters);
        radius[i] = parameters[0];
        on[i] = parameters[1];
        if (on[i] != 0)
            spheres.push_back(i);
    }
    for (int e = 0; e < force.getNumExclusions(); e++) {
        int a, b;
        force.getExclusionParticles(e, a, b);
        exclusions[a].push_back(b);
        exclusions[b].push_back(a);
    }
    for (vector<int>& list : exclusions)
        sort(list.begin(), list.end());
}

bool PairRepulsion::excluded(int a, int b) const {
    return binary_search(exclusions[a].begin(), exclusions[a].end(), b);
}

// -dE/dr of FibreForces::repulsionEnergy(): K exp(-H g/D) for the gap g = r - D >= 0, K inside; along d = x_a - x_b.
void PairRepulsion::addPair(int a, int b, const Vec3& d, double K, double H, vector<Vec3>& forces) const {
    const double r2 = d.dot(d);
    if (method != CustomNonbondedForce::NoCutoff && r2 >= cutoff*cutoff)
        return;
    if (excluded(a, b))
        return;
    const double r = sqrt(r2), D = radius[a] + radius[b], g = r - D;
    const double magnitude = on[a]*on[b]*(g >= 0 ? K*exp(-H*g/D) : K);
    const Vec3 f = d*(magnitude/r);
    forces[a] += f;
    forces[b] -= f;
}

void PairRepulsion::addForces(double K, double H, const Vec3& box, const vector<Vec3>& positions, vector<Vec3>& forces) {
    const int count = spheres.size();
    const bool periodic = method == CustomNonbondedForce::CutoffPeriodic;
    auto separation = [&](int i, int j) { // x_i - x_j, the nearest image with a periodic cut-off
        Vec3 d = positions[spheres[i]] - positions[spheres[j]];
        if (periodic)
            for (int k = 0; k < 3; k++)
                d[k] -= box[k]*floor(d[k]/box[k] + 0.5);
        return d;
    };
    // Cells at least a cut-off wide: over the box with a periodic cut-off (the nearest image), over the
    // spheres' extent without one (walls: no image, so any number of cells a side will do).
    int cells[3] = {1, 1, 1};
    Vec3 low, size = box;
    if (periodic)
        for (int k = 0; k < 3; k++)
            cells[k] = max(1, (int) floor(box[k]/cutoff));
    else if (method == CustomNonbondedForce::CutoffNonPeriodic && count > 0) {
        Vec3 high = positions[spheres[0]];
        low = high;
        for (int i = 1; i < count; i++)
            for (int k = 0; k < 3; k++) {
                low[k] = min(low[k], positions[spheres[i]][k]);
                high[k] = max(high[k], positions[spheres[i]][k]);
            }
        for (int k = 0; k < 3; k++) {
            size[k] = high[k] - low[k];
            cells[k] = (int) max(1.0, min(floor(size[k]/cutoff), 1024.0));
        }
        // no more cells than a few per sphere (a sphere far from the rest would make most of them empty)
        while ((long long) cells[0]*cells[1]*cells[2] > 8LL*count + 64) {
            int widest = 0;
            for (int k = 1; k < 3; k++)
                if (cells[k] > cells[widest])
                    widest = k;
            cells[widest] = (cells[widest] + 1)/2;
        }
    }
    const bool wrap = periodic;
    if (method == CustomNonbondedForce::NoCutoff || (wrap && (cells[0] < 3 || cells[1] < 3 || cells[2] < 3))) {
        // every pair once, in index order (a cell list of fewer than 3 cells a side would meet a pair twice)
        for (int i = 0; i < count; i++)
            for (int j = i + 1; j < count; j++)
                addPair(spheres[i], spheres[j], separation(i, j), K, H, forces);
        return;
    }
    // the cell list: each sphere in the cell of its (wrapped) position; the lists in index order
    const int numCells = cells[0]*cells[1]*cells[2];
    cellStart.assign(numCells, -1);
    cellNext.assign(count, -1);
    vector<int> last(numCells, -1);
    for (int i = 0; i < count; i++) {
        const Vec3& x = positions[spheres[i]];
        int index[3];
        for (int k = 0; k < 3; k++) {
            const double place = (wrap ? x[k] - box[k]*floor(x[k]/box[k]) : x[k] - low[k]);
            // clamped before the conversion (a position that is not finite goes to cell 0, not undefined)
            const double at = (size[k] > 0 ? place/size[k]*cells[k] : 0.0);
            index[k] = (at >= 0 ? (int) min(at, cells[k] - 1.0) : 0);
        }
        const int cell = (index[0]*cells[1] + index[1])*cells[2] + index[2];
        if (last[cell] < 0)
            cellStart[cell] = i;
        else
            cellNext[last[cell]] = i;
        last[cell] = i;
    }
    // each pair once: within a cell, and with the 13 neighbours of the upper half shell
    static const int shell[13][3] = {{0, 0, 1}, {0, 1, -1}, {0, 1, 0}, {0, 1, 1}, {1, -1, -1}, {1, -1, 0}, {1, -1, 1},
                                     {1, 0, -1}, {1, 0, 0}, {1, 0, 1}, {1, 1, -1}, {1, 1, 0}, {1, 1, 1}};
    for (int cx = 0; cx < cells[0]; cx++)
        for (int cy = 0; cy < cells[1]; cy++)
            for (int cz = 0; cz < cells[2]; cz++) {
                const int cell = (cx*cells[1] + cy)*cells[2] + cz;
                for (int i = cellStart[cell]; i >= 0; i = cellNext[i]) {
                    for (int j = cellNext[i]; j >= 0; j = cellNext[j])
                        addPair(spheres[i], spheres[j], separation(i, j), K, H, forces);
                    for (const int* s : shell) {
                        int n[3] = {cx + s[0], cy + s[1], cz + s[2]};
                        bool inside = true;
                        for (int k = 0; k < 3; k++) {
                            if (wrap)
                                n[k] = (n[k] + cells[k]) % cells[k];
                            else
                                inside = inside && n[k] >= 0 && n[k] < cells[k];
                        }
                        if (!inside)
                            continue;
                        for (int j = cellStart[(n[0]*cells[1] + n[1])*cells[2] + n[2]]; j >= 0; j = cellNext[j])
                            addPair(spheres[i], spheres[j], separation(i, j), K, H, forces);
                    }
                }
            }
}
