#ifndef OPENMMLB_SMALLMATRIX_H_
#define OPENMMLB_SMALLMATRIX_H_

/*
 * Small dense matrices for the rigid-body and constraint algebra of the fibre integrator:
 * 3x3 blocks, 6x6 mass/drag matrices acting on twists (U, Omega) and wrenches (F, T).
 */

#include "openmm/OpenMMException.h"
#include "openmm/Vec3.h"
#include <cmath>

namespace OpenMMLB {

struct Mat3 {
    double m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    static Mat3 identity(double s = 1.0) {
        Mat3 a;
        a.m[0][0] = a.m[1][1] = a.m[2][2] = s;
        return a;
    }
    /** The cross-product matrix [v]x, with [v]x w = v x w. */
    static Mat3 cross(const OpenMM::Vec3& v) {
        Mat3 a;
        a.m[0][1] = -v[2]; a.m[0][2] = v[1];
        a.m[1][0] = v[2];  a.m[1][2] = -v[0];
        a.m[2][0] = -v[1]; a.m[2][1] = v[0];
        return a;
    }
    OpenMM::Vec3 operator*(const OpenMM::Vec3& v) const {
        return OpenMM::Vec3(m[0][0]*v[0] + m[0][1]*v[1] + m[0][2]*v[2],
                            m[1][0]*v[0] + m[1][1]*v[1] + m[1][2]*v[2],
                            m[2][0]*v[0] + m[2][1]*v[1] + m[2][2]*v[2]);
    }
    Mat3 operator*(const Mat3& b) const {
        Mat3 c;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++)
                    c.m[i][j] += m[i][k]*b.m[k][j];
        return c;
    }
    Mat3 operator+(const Mat3& b) const {
        Mat3 c;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                c.m[i][j] = m[i][j] + b.m[i][j];
        return c;
    }
    Mat3 operator-(const Mat3& b) const {
        Mat3 c;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                c.m[i][j] = m[i][j] - b.m[i][j];
        return c;
    }
    Mat3 operator*(double s) const {
        Mat3 c;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                c.m[i][j] = m[i][j]*s;
        return c;
    }
    Mat3 transpose() const {
        Mat3 c;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                c.m[i][j] = m[j][i];
        return c;
    }
    /** Inverse by cofactors; throws if singular. */
    Mat3 inverse() const {
        Mat3 c;
        c.m[0][0] = m[1][1]*m[2][2] - m[1][2]*m[2][1];
        c.m[0][1] = m[0][2]*m[2][1] - m[0][1]*m[2][2];
        c.m[0][2] = m[0][1]*m[1][2] - m[0][2]*m[1][1];
        c.m[1][0] = m[1][2]*m[2][0] - m[1][0]*m[2][2];
        c.m[1][1] = m[0][0]*m[2][2] - m[0][2]*m[2][0];
        c.m[1][2] = m[0][2]*m[1][0] - m[0][0]*m[1][2];
        c.m[2][0] = m[1][0]*m[2][1] - m[1][1]*m[2][0];
        c.m[2][1] = m[0][1]*m[2][0] - m[0][0]*m[2][1];
        c.m[2][2] = m[0][0]*m[1][1] - m[0][1]*m[1][0];
        const double det = m[0][0]*c.m[0][0] + m[0][1]*c.m[1][0] + m[0][2]*c.m[2][0];
        if (!(std::fabs(det) > 0))
            throw OpenMM::OpenMMException("FibreIntegrator: singular 3x3 matrix in the constraint solve");
        return c*(1.0/det);
    }
    /** Rotation by the rotation vector phi (angle |phi| about phi/|phi|), Rodrigues' formula. */
    static Mat3 rotation(const OpenMM::Vec3& phi) {
        const double angle = std::sqrt(phi.dot(phi));
        if (angle == 0)
            return identity();
        const OpenMM::Vec3 axis = phi/angle;
        const Mat3 K = cross(axis);
        return identity() + K*std::sin(angle) + (K*K)*(1 - std::cos(angle));
    }
};

/** A 6x6 matrix on twists (U, Omega) / wrenches (F, T), stored in 3x3 blocks [tt tr; rt rr]. */
struct Mat6 {
    double m[6][6] = {};
    static Mat6 fromBlocks(const Mat3& tt, const Mat3& tr, const Mat3& rt, const Mat3& rr) {
        Mat6 a;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                a.m[i][j] = tt.m[i][j];
                a.m[i][3+j] = tr.m[i][j];
                a.m[3+i][j] = rt.m[i][j];
                a.m[3+i][3+j] = rr.m[i][j];
            }
        return a;
    }
    Mat3 block(int bi, int bj) const {
        Mat3 b;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                b.m[i][j] = m[3*bi+i][3*bj+j];
        return b;
    }
    /**
     * Solve A X = B for K right-hand sides at once by Gaussian elimination with partial pivoting (A
     * is SPD here): one elimination of A carries all K columns of B, each getting the same pivots and
     * operations as it would alone. b is K columns, row-major (b[i*K + k]); x the same.
     */
    template <int K>
    void solveMany(const double* b, double* x) const {
        double a[6][6+K];
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++)
                a[i][j] = m[i][j];
            for (int k = 0; k < K; k++)
                a[i][6+k] = b[i*K + k];
        }
        for (int col = 0; col < 6; col++) {
            int pivot = col;
            for (int row = col+1; row < 6; row++)
                if (std::fabs(a[row][col]) > std::fabs(a[pivot][col]))
                    pivot = row;
            if (!(std::fabs(a[pivot][col]) > 0))
                throw OpenMM::OpenMMException("FibreIntegrator: singular 6x6 mass matrix");
            for (int j = 0; j < 6+K; j++)
                std::swap(a[col][j], a[pivot][j]);
            for (int row = col+1; row < 6; row++) {
                const double factor = a[row][col]/a[col][col];
                for (int j = col; j < 6+K; j++)
                    a[row][j] -= factor*a[col][j];
            }
        }
        for (int k = 0; k < K; k++)
            for (int i = 5; i >= 0; i--) {
                double s = a[i][6+k];
                for (int j = i+1; j < 6; j++)
                    s -= a[i][j]*x[j*K + k];
                x[i*K + k] = s/a[i][i];
            }
    }
    /** Solve A x = b (A is SPD here). */
    void solve(const double b[6], double x[6]) const {
        solveMany<1>(b, x);
    }
    /** The inverse: A X = I for the six columns at once (the same bits as six calls of solve()). */
    Mat6 inverse() const {
        double identity[36] = {};
        for (int i = 0; i < 6; i++)
            identity[i*6 + i] = 1.0;
        Mat6 inv;
        solveMany<6>(identity, &inv.m[0][0]);
        return inv;
    }
};

} // namespace OpenMMLB

#endif
