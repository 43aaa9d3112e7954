#include "FibreForces.h"
#include "openmm/OpenMMException.h"
#include <iomanip>
#include <sstream>

using namespace OpenMMLB;
using namespace std;

// theta^2 = 4 asin(sqrt(v))^2 with v = |t2 - t1|^2/4 = sin^2(theta/2), t1, t2 the unit bond vectors.
// Near straight it switches to the series 4 v (1 + v/3), so an exactly straight fibre has zero force
// and no NaN (the series differs from the exact form by less than 1e-24 below the switch).
static const char* bendingGeometry =
    "theta2 = select(step(v - 1e-12), 4*asin(sqrt(v))^2, 4*v*(1 + v/3));"
    "v = ((t2x - t1x)^2 + (t2y - t1y)^2 + (t2z - t1z)^2)/4;"
    "t1x = (x2 - x1)/l1; t1y = (y2 - y1)/l1; t1z = (z2 - z1)/l1;"
    "t2x = (x3 - x2)/l2; t2y = (y3 - y2)/l2; t2z = (z3 - z2)/l2;"
    "l1 = sqrt((x2 - x1)^2 + (y2 - y1)^2 + (z2 - z1)^2);"
    "l2 = sqrt((x3 - x2)^2 + (y3 - y2)^2 + (z3 - z2)^2)";

string FibreForces::bendingEnergy(bool withRestAngle) {
    if (!withRestAngle)
        return string("0.5*kb*theta2;") + bendingGeometry;
    // With a rest angle (eq. 2): (kb/2)(theta - theta0)^2 = (kb/2)(theta^2 - 2 theta0 theta + theta0^2).
    // theta itself is a cone at straight (its gradient has no direction there), so below the same
    // switch the linear term is left out: an exactly straight joint with theta0 > 0 feels no force (an
    // unstable equilibrium, by symmetry) and the energy steps by at most kb theta0 * 2e-6 there.
    return string("0.5*kb*(theta2 - 2*theta0*theta + theta0^2);"
                  "theta = select(step(v - 1e-12), 2*asin(sqrt(v)), 0);") + bendingGeometry;
}

// Eq. 18 as an energy: E(g) = (K D/H) exp(-H g/D) for the gap g = r - D >= 0, and K D/H - K g inside,
// so that -dE/dr = K exp(-H g/D) and K.
string FibreForces::repulsionEnergy() {
    return "on1*on2*select(step(g), A*exp(-lb_repulsion_H*g/Dij), A - lb_repulsion_K*g);"
           "A = lb_repulsion_K*Dij/lb_repulsion_H; g = r - Dij; Dij = radius1 + radius2";
}

string FibreForces::wallEnergy(int axis, double length) {
    if (axis < 0 || axis > 2) {
        stringstream msg;
        msg << "FibreForces::wallEnergy: axis = " << axis << " is not allowed: use 0 (x), 1 (y) or 2 (z)";
        throw OpenMM::OpenMMException(msg.str());
    }
    const char c = "xyz"[axis];
    stringstream e;
    e << setprecision(17);
    e << "on*(e1 + e2);"
      << "e1 = select(step(g1), A*exp(-lb_repulsion_H*g1/D), A - lb_repulsion_K*g1); g1 = " << c << " - radius;"
      << "e2 = select(step(g2), A*exp(-lb_repulsion_H*g2/D), A - lb_repulsion_K*g2); g2 = " << length << " - " << c << " - radius;"
      << "A = lb_repulsion_K*D/lb_repulsion_H; D = 2*radius";
    return e.str();
}
