// Small dense linear algebra on caller-owned row-major arrays (no allocation): what the
// general-6R elimination (general.cpp) needs beyond linalg.hpp's fixed 3x3 and 6x6 kit.
//   - left null space of a tall matrix (Householder QR), with its rank margin;
//   - least squares (Householder QR);
//   - LU with partial pivoting, and a null vector by LU with complete pivoting;
//   - the eigenvalues of a real square matrix (balancing, Hessenberg reduction by
//     stabilised elimination, Francis double-shift QR: the EISPACK balanc/elmhes/hqr path).
// Sizes are bounded by kDenseMax rows and columns.
#pragma once

namespace offsetik::dense {

inline constexpr int kDenseMax = 24;

// N (k x m, row-major, k = m - rank) with orthonormal rows and N·A = 0 for A (m x n, n <= m):
// the last m - n columns of A's Householder Q (transposed).  Returns |R_nn| / |R_11|-like
// margin: the smallest |R_ii| over the largest (0 when A has rank < n).
double left_null_space(const double* A, int m, int n, double* N);

// Least squares min |A x − b| for A (m x n, m >= n, full column rank) by Householder QR.
// Returns false when A is numerically rank deficient (then x is not written).
bool lstsq(const double* A, int m, int n, const double* b, double* x);

// Householder QR of A (m x n, m >= n) kept for several least-squares solves.
struct QR {
    int m = 0, n = 0;
    double a[kDenseMax * kDenseMax];  // R above the diagonal, Householder vectors below
    double rdiag[kDenseMax], beta[kDenseMax];
    bool full_rank = false;
};
void qr_factor(const double* A, int m, int n, QR& f);
// min |A x − b| with A's factorisation; false when A is rank deficient.
bool qr_solve(const QR& f, const double* b, double* x);

// A unit vector v with A v ≈ 0 for a nearly singular A (n x n, overwritten) by two steps
// of inverse iteration on its LU with partial pivoting (zero pivots replaced by tiny ones).
void inverse_iteration(double* A, int n, double* v);

// LU with partial pivoting of A (n x n, overwritten); returns the smallest |pivot| over the
// largest (0 for an exactly singular matrix).  piv[i]: row swapped with row i at step i.
double lu(double* A, int n, int* piv);
// Solve A X = B with A's LU from lu(); B is n x nrhs row-major, overwritten by X.
void lu_solve(const double* LU, int n, const int* piv, double* B, int nrhs);

// A unit vector v with A v ≈ 0 for A (n x n, overwritten) by LU with complete pivoting
// (the last pivot set to zero).  Returns the last pivot over the first (small when A is
// singular), and writes the second-to-last over the first to second (a null space of
// dimension two shows as a small second value too).
double null_vector(double* A, int n, double* v, double& second);

// Eigenvalues (wr + i wi) of A (n x n, overwritten).  Returns false when the QR iteration
// did not converge (then the values are not to be used).
bool eigenvalues(double* A, int n, double* wr, double* wi);

}  // namespace offsetik::dense
