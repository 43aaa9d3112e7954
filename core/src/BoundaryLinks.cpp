/* The fluid's boundary links: walls (eq. 13) and spheres, with the spheres' drag sums (eq. 14). */

#include "openmmlb/BoundaryLinks.h"
#include "openmmlb/D3Q15.h"
#include "RigidMotion.h"
#include <algorithm>
#include <cmath>
#include "openmm/OpenMMException.h"
#include <unordered_map>

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

void BoundaryLinks::buildWalls(const LBGrid& grid, const double wallVelocity[3][2][3], long long stride) {
    // Every link that leaves the box through a wall bounces back from it (eq. 13). A link through an
    // edge or a corner crosses several walls; each component t of the velocity it sees is the mean,
    // over the walls it crosses that are not normal to t, of their t-components. That keeps the mass
    // at every node: the links of a node through one wall W are symmetric under the reflection
    // c_t -> -c_t along each axis t of W, so sum_q w_q c_q,t U_W,t vanishes over them, provided each
    // pair of mirror links sees U_W,t with the same weight; the reflection changes only whether a
    // link crosses a wall normal to t, which this rule ignores. Two walls sliding along their common
    // edge at U give its links U; walls on one axis only (Couette) have no edges: plain eq. 13.
    wall.clear();
    wallBuffer.clear();
    wallPairs.clear();
    if (!grid.walls[0] && !grid.walls[1] && !grid.walls[2])
        return;
    const PopulationLayout even(grid, 0, stride);
    for (int i = 0; i < grid.n[0]; i++)
        for (int j = 0; j < grid.n[1]; j++)
            for (int k = 0; k < grid.n[2]; k++) {
                const int x[3] = {i, j, k};
                const long long node = grid.index(i, j, k);
                for (int q = 1; q < lattice::Q; q++) {
                    double U[3] = {0, 0, 0};
                    int count[3] = {0, 0, 0}, crossed = 0;
                    unsigned char walls = 0;
                    for (int d = 0; d < 3; d++) {
                        const int y = x[d] + lattice::c[q][d];
                        if (grid.walls[d] && (y < 0 || y >= grid.n[d])) {
                            const int side = (y < 0 ? 0 : 1);
                            walls |= (unsigned char) (1 << (2*d + side));
                            for (int t = 0; t < 3; t++)
                                if (t != d) {
                                    U[t] += wallVelocity[d][side][t];
                                    count[t]++;
                                }
                            crossed++;
                        }
                    }
                    if (crossed == 0)
                        continue;
                    for (int t = 0; t < 3; t++)
                        if (count[t] > 1)
                            U[t] /= count[t];
                    WallLink link;
                    link.node = node;
                    link.slot[0] = even.post(q, node, i, j, k);
                    link.slot[1] = even.bounced(q, node, i, j, k);
                    link.shift = lattice::movingWallShift(q, lattice::cdot(q, U)); // eq. 13: g_opp = g* - 6 w c.U
                    link.q = q;
                    link.walls = walls;
                    wall.push_back(link);
                }
            }
    wallBuffer.resize(wall.size());
    pairWalls();
}

void BoundaryLinks::pairWalls() {
    // The link from x along c_q is read at (opp q, x) and bounced to (q, y), y = x + c_q wrapped; the
    // link from y along c_(opp q) crosses the mirrored walls (y lies on their far side) and is read at
    // (q, y) and bounced to (opp q, x): every wall link has that partner, found by its places.
    unordered_map<long long, long long> bySlot;
    bySlot.reserve(wall.size());
    for (size_t l = 0; l < wall.size(); l++)
        bySlot[wall[l].slot[0]] = l;
    vector<char> done(wall.size(), 0);
    for (size_t l = 0; l < wall.size(); l++) {
        if (done[l])
            continue;
        const auto found = bySlot.find(wall[l].slot[1]);
        if (found == bySlot.end() || done[found->second] || found->second == (long long) l || wall[found->second].slot[1] != wall[l].slot[0])
            throw OpenMM::OpenMMException("LBFluidForce: internal error: a wall link has no partner through the periodic storage");
        const long long b = found->second;
        done[l] = done[b] = 1;
        wallPairs.push_back(WallPair{{wall[l].slot[0], wall[l].slot[1]}, {wall[l].shift, wall[b].shift}, {wall[l].node, wall[b].node}});
    }
    // in the order of their places, so that a pass walks the arrays one after another
    sort(wallPairs.begin(), wallPairs.end(), [](const WallPair& x, const WallPair& y) { return x.slot[0] < y.slot[0]; });
}

void BoundaryLinks::buildSpheres(const LBGrid& grid, const SolidMap& map, const vector<LBSphere>& spheres, long long stride) {
    sphere.assign(spheres.size(), vector<SphereLink>());
    moments.assign(spheres.size(), LinkMoments());
    hot.assign(spheres.size(), vector<HotLink>());
    posts.assign(spheres.size(), vector<double>());
    for (int s = 0; s < (int) spheres.size(); s++)
        buildSphere(grid, map, spheres, s, stride);
    countSphereLinks();
}

void BoundaryLinks::makeHot(int s) {
    const vector<SphereLink>& links = sphere[s];
    vector<HotLink>& records = hot[s];
    records.resize(links.size());
    for (size_t l = 0; l < links.size(); l++) {
        HotLink& h = records[l];
        h.slot[0] = links[l].slot[0];
        h.slot[1] = links[l].slot[1];
        for (int d = 0; d < 3; d++)
            h.arm[d] = (float) links[l].arm[d]; // half-integers: exact
        h.q = links[l].q;
    }
    posts[s].resize(links.size());
}

void BoundaryLinks::countSphereLinks() {
    numSphereLinks = 0;
    for (const vector<SphereLink>& links : sphere)
        numSphereLinks += links.size();
}

BoundaryLinks::Image BoundaryLinks::imageOf(const LBGrid& grid, const SolidMap& map, const LBSphere& sphere) {
    Image image;
    for (int d = 0; d < 3; d++) {
        image.centre[d] = map.onGrid(sphere.centre[d], d);
        image.shift[d] = (grid.walls[d] ? 0.0 : grid.n[d]*floor(sphere.centre[d]/grid.n[d])); // a whole number of boxes
    }
    return image;
}

BoundaryLinks::SphereLink BoundaryLinks::makeLink(const LBGrid& grid, const PopulationLayout& even, const Image& image, const int x[3],
                                                  long long node, long long inside, int q) {
    SphereLink link;
    link.node = node;
    link.inside = inside;
    link.q = q;
    link.slot[0] = even.post(q, node, x[0], x[1], x[2]);
    link.slot[1] = even.bounced(q, node, x[0], x[1], x[2]);
    for (int d = 0; d < 3; d++) {
        // b = x + c/2 in the image nearest the centre: half-integers plus whole boxes, exact
        double b = x[d] + 0.5*lattice::c[q][d];
        if (!grid.walls[d]) {
            const double r = b - image.centre[d];
            b += (2*r > grid.n[d] ? -grid.n[d] : (2*r < -grid.n[d] ? grid.n[d] : 0));
        }
        link.point[d] = b + image.shift[d];
    }
    return link;
}

void BoundaryLinks::addLinksInto(const LBGrid& grid, const SolidMap& map, const PopulationLayout& even, const Image& image, const int y[3],
                                 long long inside, vector<SphereLink>& links) {
    // from each fluid node x = y - c_q that is not beyond a wall
    for (int q = 1; q < lattice::Q; q++) {
        int x[3];
        bool beyondWall = false;
        for (int d = 0; d < 3; d++) {
            x[d] = y[d] - lattice::c[q][d];
            beyondWall = beyondWall || (grid.walls[d] && (x[d] < 0 || x[d] >= grid.n[d]));
            x[d] = grid.wrap(x[d], d);
        }
        const long long node = grid.index(x[0], x[1], x[2]);
        if (!beyondWall && map.ownerOf(node) < 0)
            links.push_back(makeLink(grid, even, image, x, node, inside, q));
    }
}

void BoundaryLinks::setArm(SphereLink& link, const OpenMM::Vec3& anchor) {
    // (b - A) x c: half-integers, exact
    double r0[3];
    const double c[3] = {(double) lattice::c[link.q][0], (double) lattice::c[link.q][1], (double) lattice::c[link.q][2]};
    for (int d = 0; d < 3; d++)
        r0[d] = link.point[d] - anchor[d];
    cross(r0, c, link.arm);
}

void BoundaryLinks::buildSphere(const LBGrid& grid, const SolidMap& map, const vector<LBSphere>& spheres, int s, long long stride) {
    // Every link from a fluid node x into a solid node y = x + c_q (not through a wall) belongs to
    // the owner of y; the boundary point is half-way along it. Found from the sphere's solid nodes,
    // each looking back along every c_q.
    vector<SphereLink>& links = sphere[s];
    links.clear();
    const PopulationLayout even(grid, 0, stride);
    const Image image = imageOf(grid, map, spheres[s]);
    int lo[3], hi[3];
    double centre[3];
    map.reach(spheres[s], centre, lo, hi);
    for (int iu = lo[0]; iu <= hi[0]; iu++)
        for (int ju = lo[1]; ju <= hi[1]; ju++)
            for (int ku = lo[2]; ku <= hi[2]; ku++) {
                const int y[3] = {map.wrapInto(iu, 0), map.wrapInto(ju, 1), map.wrapInto(ku, 2)};
                const long long inside = grid.index(y[0], y[1], y[2]);
                if (map.ownerOf(inside) != s)
                    continue;
                addLinksInto(grid, map, even, image, y, inside, links);
            }
    sort(links.begin(), links.end());
    sumMoments(s);
    makeHot(s);
}

void BoundaryLinks::changedNodes(const LBGrid& grid, const SolidMap& map, const vector<long long>& candidates, int numSpheres,
                                 vector<vector<long long>>& changed) {
    changed.resize(numSpheres);
    for (vector<long long>& nodes : changed)
        nodes.clear();
    for (long long node : candidates) {
        const int before = map.ownerOf(node), after = map.proposedOwner(node);
        if (before == after)
            continue;
        if (before >= 0 && before < numSpheres)
            changed[before].push_back(node);
        if (after >= 0)
            changed[after].push_back(node);
        if ((before < 0) == (after < 0))
            continue;
        for (int q = 1; q < lattice::Q; q++) {
            const int nearBy = map.proposedOwner(grid.neighbour(node, q, +1)); // x links into it
            if (nearBy >= 0)
                changed[nearBy].push_back(node);
        }
    }
    for (vector<long long>& nodes : changed) {
        sort(nodes.begin(), nodes.end());
        nodes.erase(unique(nodes.begin(), nodes.end()), nodes.end());
    }
}

void BoundaryLinks::changedSpheres(const LBGrid& grid, const SolidMap& map, const vector<long long>& candidates, int numSpheres,
                                   vector<char>& changed) {
    changed.assign(numSpheres, 0);
    for (long long node : candidates) {
        const int before = map.ownerOf(node), after = map.proposedOwner(node);
        if (before == after)
            continue;
        if (before >= 0 && before < numSpheres)
            changed[before] = 1;
        if (after >= 0)
            changed[after] = 1;
        if ((before < 0) == (after < 0))
            continue;
        for (int q = 1; q < lattice::Q; q++) {
            const int nearBy = map.proposedOwner(grid.neighbour(node, q, +1));
            if (nearBy >= 0)
                changed[nearBy] = 1;
        }
    }
}

void BoundaryLinks::relinkSphere(const LBGrid& grid, const SolidMap& map, const vector<LBSphere>& spheres, int s, long long stride,
                                 const vector<long long>& changed) {
    // A link x -> y exists while x is fluid and y is the sphere's: only the links with x or y among
    // the changed nodes can go or come.
    vector<SphereLink>& links = sphere[s];
    LinkMoments& m = moments[s];
    const bool hadLinks = !links.empty();
    // a 64-bit filter of the changed nodes first: most links touch none of them
    auto bit = [](long long node) { return 1ull << (((unsigned long long) node*0x9E3779B97F4A7C15ull) >> 58); };
    unsigned long long filter = 0;
    for (long long node : changed)
        filter |= bit(node);
    auto isChanged = [&](long long node) {
        return (filter & bit(node)) != 0 && binary_search(changed.begin(), changed.end(), node);
    };
    links.erase(remove_if(links.begin(), links.end(), [&](const SphereLink& link) {
        if (!isChanged(link.node) && !isChanged(link.inside))
            return false;
        addTerms(m, link, -1.0);
        return true;
    }), links.end());
    const size_t kept = links.size();
    const PopulationLayout even(grid, 0, stride);
    const Image image = imageOf(grid, map, spheres[s]);
    for (long long n : changed) {
        int p[3];
        grid.coordinates(n, p);
        const int owner = map.ownerOf(n);
        if (owner == s) {
            // n is the sphere's: the links into it from its fluid neighbours
            addLinksInto(grid, map, even, image, p, n, links);
        }
        else if (owner < 0) {
            // n is fluid: its links into the sphere's nodes (those that changed too come above)
            for (int q = 1; q < lattice::Q; q++) {
                if (grid.crossesWall(p, q))
                    continue;
                const long long inside = grid.neighbour(p[0], p[1], p[2], q, +1);
                if (map.ownerOf(inside) == s && !isChanged(inside))
                    links.push_back(makeLink(grid, even, image, p, n, inside, q));
            }
        }
    }
    // the new links' arms about the anchor, and their terms; all afresh if the first link changed
    for (size_t l = kept; l < links.size(); l++) {
        setArm(links[l], m.anchor);
        addTerms(m, links[l], 1.0);
    }
    sort(links.begin() + kept, links.end());
    inplace_merge(links.begin(), links.begin() + kept, links.end());
    const bool sameAnchor = hadLinks && !links.empty() && links[0].point[0] == m.anchor[0] && links[0].point[1] == m.anchor[1] &&
                            links[0].point[2] == m.anchor[2];
    if (sameAnchor)
        weigh(m);
    else
        sumMoments(s);
    makeHot(s);
}

void BoundaryLinks::addTerms(LinkMoments& m, const SphereLink& link, double sign) {
    const int* c = lattice::c[link.q];
    const int speed = (c[0]*c[0] + c[1]*c[1] + c[2]*c[2] == 1 ? 0 : 1);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            m.cc[speed].m[i][j] += sign*(c[i]*c[j]);
            m.ca[speed].m[i][j] += sign*(c[i]*link.arm[j]);
            m.aa[speed].m[i][j] += sign*(link.arm[i]*link.arm[j]);
        }
}

void BoundaryLinks::weigh(LinkMoments& m) {
    const double k[2] = {6.0*lattice::w[1], 6.0*lattice::w[lattice::Q-1]}; // |c|^2 = 1, 3
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            m.M0.m[i][j] = k[0]*m.cc[0].m[i][j] + k[1]*m.cc[1].m[i][j];
            m.A1.m[i][j] = k[0]*m.ca[0].m[i][j] + k[1]*m.ca[1].m[i][j];
            m.A2.m[i][j] = k[0]*m.aa[0].m[i][j] + k[1]*m.aa[1].m[i][j];
        }
}

void BoundaryLinks::sumMoments(int s) {
    // The links' arms about the first link's boundary point A, (b - A) x c: half-integers, exact.
    vector<SphereLink>& links = sphere[s];
    LinkMoments& m = moments[s];
    m = LinkMoments();
    if (links.empty())
        return;
    for (int d = 0; d < 3; d++)
        m.anchor[d] = links[0].point[d];
    for (SphereLink& link : links) {
        setArm(link, m.anchor);
        addTerms(m, link, 1.0);
    }
    weigh(m);
}

void BoundaryLinks::drag(const LinkMoments& m, const double centre[3], double drag[6][6]) {
    // sum k J J^T with J = (c, r x c), r = b - R = r0 - delta, delta = R - anchor, X = [delta]x,
    // so r x c = a - X c:  tt = M0,  tr = A1 + M0 X,  rt = tr^T,  rr = A2 + A1^T X - X A1 - X M0 X.
    const Mat3 X = Mat3::cross(OpenMM::Vec3(centre[0], centre[1], centre[2]) - m.anchor);
    const Mat3 tr = m.A1 + m.M0*X, rr = m.A2 + m.A1.transpose()*X - X*m.A1 - X*(m.M0*X);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            drag[i][j] = m.M0.m[i][j];
            drag[i][3+j] = drag[3+j][i] = tr.m[i][j];
            // exactly symmetric, as the sum it replaces
            drag[3+i][3+j] = (i == j ? rr.m[i][j] : 0.5*(rr.m[i][j] + rr.m[j][i]));
        }
}
