#ifndef OPENMMLB_RIGIDMOTION_H_
#define OPENMMLB_RIGIDMOTION_H_

/* Two small vector helpers of the fluid's sphere passes (core/src only). */

#include "openmmlb/SolidMap.h"

namespace OpenMMLB {

inline void cross(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1]*b[2] - a[2]*b[1];
    out[1] = a[2]*b[0] - a[0]*b[2];
    out[2] = a[0]*b[1] - a[1]*b[0];
}

/** Rigid-body velocity of a sphere at lever arm r: U + Omega x r. */
inline void rigidVelocity(const LBSphere& s, const double r[3], double u[3]) {
    cross(s.angularVelocity, r, u);
    for (int d = 0; d < 3; d++)
        u[d] += s.velocity[d];
}

} // namespace OpenMMLB

#endif
