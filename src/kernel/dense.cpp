#include "offsetik/dense.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace offsetik::dense {

namespace {
constexpr double kEpsD = std::numeric_limits<double>::epsilon();
inline double sign_of(double a, double b) { return b >= 0.0 ? std::fabs(a) : -std::fabs(a); }
}  // namespace

double left_null_space(const double* A_in, int m, int n, double* N) {
    // Householder QR with column pivoting of a copy of A; Q's last m - n columns span the
    // left null space.
    double A[kDenseMax * kDenseMax];
    double V[kDenseMax * kDenseMax];  // Householder vectors, one per column step (length m)
    double beta[kDenseMax];
    double cn[kDenseMax];
    for (int i = 0; i < m * n; ++i) A[i] = A_in[i];
    for (int j = 0; j < n; ++j) {
        double s = 0.0;
        for (int i = 0; i < m; ++i) s += A[i * n + j] * A[i * n + j];
        cn[j] = s;
    }
    double rmax = 0.0, rmin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < n; ++k) {
        // pivot: the remaining column of largest norm
        int jp = k;
        for (int j = k + 1; j < n; ++j)
            if (cn[j] > cn[jp]) jp = j;
        if (jp != k) {
            for (int i = 0; i < m; ++i) std::swap(A[i * n + k], A[i * n + jp]);
            std::swap(cn[k], cn[jp]);
        }
        double alpha = 0.0;
        for (int i = k; i < m; ++i) alpha += A[i * n + k] * A[i * n + k];
        alpha = std::sqrt(alpha);
        double* v = V + k * m;
        for (int i = 0; i < m; ++i) v[i] = 0.0;
        if (alpha == 0.0) {
            beta[k] = 0.0;
            rmin = 0.0;
            continue;
        }
        const double a0 = A[k * n + k];
        const double r = a0 >= 0.0 ? -alpha : alpha;  // R_kk
        v[k] = a0 - r;
        for (int i = k + 1; i < m; ++i) v[i] = A[i * n + k];
        double vv = 0.0;
        for (int i = k; i < m; ++i) vv += v[i] * v[i];
        beta[k] = vv > 0.0 ? 2.0 / vv : 0.0;
        // apply H = I − β v vᵀ to the remaining columns
        for (int j = k; j < n; ++j) {
            double s = 0.0;
            for (int i = k; i < m; ++i) s += v[i] * A[i * n + j];
            s *= beta[k];
            for (int i = k; i < m; ++i) A[i * n + j] -= s * v[i];
        }
        for (int j = k + 1; j < n; ++j) cn[j] -= A[k * n + j] * A[k * n + j];
        rmax = std::max(rmax, std::fabs(r));
        rmin = std::min(rmin, std::fabs(r));
    }
    // N rows: Q e_j for j = n .. m−1, Q = H_0 H_1 ... H_{n−1}
    for (int j = n; j < m; ++j) {
        double x[kDenseMax];
        for (int i = 0; i < m; ++i) x[i] = i == j ? 1.0 : 0.0;
        for (int k = n - 1; k >= 0; --k) {
            const double* v = V + k * m;
            double s = 0.0;
            for (int i = k; i < m; ++i) s += v[i] * x[i];
            s *= beta[k];
            for (int i = k; i < m; ++i) x[i] -= s * v[i];
        }
        for (int i = 0; i < m; ++i) N[(j - n) * m + i] = x[i];
    }
    return rmax > 0.0 ? rmin / rmax : 0.0;
}

bool lstsq(const double* A_in, int m, int n, const double* b_in, double* x) {
    double A[kDenseMax * kDenseMax], b[kDenseMax], rdiag[kDenseMax];
    for (int i = 0; i < m * n; ++i) A[i] = A_in[i];
    for (int i = 0; i < m; ++i) b[i] = b_in[i];
    double rmax = 0.0;
    for (int k = 0; k < n; ++k) {
        double alpha = 0.0;
        for (int i = k; i < m; ++i) alpha += A[i * n + k] * A[i * n + k];
        alpha = std::sqrt(alpha);
        if (alpha == 0.0) return false;
        const double a0 = A[k * n + k];
        const double r = a0 >= 0.0 ? -alpha : alpha;
        double v[kDenseMax];
        v[k] = a0 - r;
        for (int i = k + 1; i < m; ++i) v[i] = A[i * n + k];
        double vv = 0.0;
        for (int i = k; i < m; ++i) vv += v[i] * v[i];
        const double beta = 2.0 / vv;
        for (int j = k; j < n; ++j) {
            double s = 0.0;
            for (int i = k; i < m; ++i) s += v[i] * A[i * n + j];
            s *= beta;
            for (int i = k; i < m; ++i) A[i * n + j] -= s * v[i];
        }
        double s = 0.0;
        for (int i = k; i < m; ++i) s += v[i] * b[i];
        s *= beta;
        for (int i = k; i < m; ++i) b[i] -= s * v[i];
        rdiag[k] = r;
        rmax = std::max(rmax, std::fabs(r));
    }
    for (int k = 0; k < n; ++k)
        if (std::fabs(rdiag[k]) <= 1e3 * kEpsD * rmax) return false;
    for (int k = n - 1; k >= 0; --k) {
        double s = b[k];
        for (int j = k + 1; j < n; ++j) s -= A[k * n + j] * x[j];
        x[k] = s / rdiag[k];
    }
    return true;
}

void qr_factor(const double* A, int m, int n, QR& f) {
    f.m = m;
    f.n = n;
    double* a = f.a;
    for (int i = 0; i < m * n; ++i) a[i] = A[i];
    double rmax = 0.0;
    f.full_rank = true;
    for (int k = 0; k < n; ++k) {
        double alpha = 0.0;
        for (int i = k; i < m; ++i) alpha += a[i * n + k] * a[i * n + k];
        alpha = std::sqrt(alpha);
        const double a0 = a[k * n + k];
        const double r = a0 >= 0.0 ? -alpha : alpha;
        // v = (a0 − r, a[k+1..m−1][k]) stored in place of the column (v_k in a[k][k])
        a[k * n + k] = a0 - r;
        double vv = 0.0;
        for (int i = k; i < m; ++i) vv += a[i * n + k] * a[i * n + k];
        f.beta[k] = vv > 0.0 ? 2.0 / vv : 0.0;
        for (int j = k + 1; j < n; ++j) {
            double s = 0.0;
            for (int i = k; i < m; ++i) s += a[i * n + k] * a[i * n + j];
            s *= f.beta[k];
            for (int i = k; i < m; ++i) a[i * n + j] -= s * a[i * n + k];
        }
        f.rdiag[k] = r;
        rmax = std::max(rmax, std::fabs(r));
    }
    for (int k = 0; k < n; ++k)
        if (!(std::fabs(f.rdiag[k]) > 1e3 * kEpsD * rmax)) f.full_rank = false;
}

bool qr_solve(const QR& f, const double* b_in, double* x) {
    if (!f.full_rank) return false;
    const int m = f.m, n = f.n;
    const double* a = f.a;
    double b[kDenseMax];
    for (int i = 0; i < m; ++i) b[i] = b_in[i];
    for (int k = 0; k < n; ++k) {
        double s = 0.0;
        for (int i = k; i < m; ++i) s += a[i * n + k] * b[i];
        s *= f.beta[k];
        for (int i = k; i < m; ++i) b[i] -= s * a[i * n + k];
    }
    for (int k = n - 1; k >= 0; --k) {
        double s = b[k];
        for (int j = k + 1; j < n; ++j) s -= a[k * n + j] * x[j];
        x[k] = s / f.rdiag[k];
    }
    return true;
}

void inverse_iteration(double* A, int n, double* v) {
    int piv[kDenseMax];
    double amax = 0.0;
    for (int i = 0; i < n * n; ++i) amax = std::max(amax, std::fabs(A[i]));
    lu(A, n, piv);
    const double tiny = kEpsD * (amax > 0.0 ? amax : 1.0);
    for (int k = 0; k < n; ++k)
        if (std::fabs(A[k * n + k]) < tiny) A[k * n + k] = A[k * n + k] < 0.0 ? -tiny : tiny;
    // a start with no special direction, then two solves, normalised
    for (int i = 0; i < n; ++i) v[i] = 1.0 + 0.1 * i * ((i & 1) ? -1.0 : 1.0);
    for (int pass = 0; pass < 2; ++pass) {
        lu_solve(A, n, piv, v, 1);
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += v[i] * v[i];
        s = 1.0 / std::sqrt(s);
        if (!std::isfinite(s)) return;
        for (int i = 0; i < n; ++i) v[i] *= s;
    }
}

double lu(double* A, int n, int* piv) {
    double pmax = 0.0, pmin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < n; ++k) {
        int p = k;
        double best = std::fabs(A[k * n + k]);
        for (int i = k + 1; i < n; ++i) {
            const double a = std::fabs(A[i * n + k]);
            if (a > best) {
                best = a;
                p = i;
            }
        }
        piv[k] = p;
        if (p != k)
            for (int j = 0; j < n; ++j) std::swap(A[k * n + j], A[p * n + j]);
        pmax = std::max(pmax, best);
        pmin = std::min(pmin, best);
        if (best == 0.0) continue;
        const double inv = 1.0 / A[k * n + k];
        for (int i = k + 1; i < n; ++i) {
            const double f = A[i * n + k] * inv;
            A[i * n + k] = f;
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
        }
    }
    return pmax > 0.0 ? pmin / pmax : 0.0;
}

void lu_solve(const double* LU, int n, const int* piv, double* B, int nrhs) {
    for (int k = 0; k < n; ++k)
        if (piv[k] != k)
            for (int c = 0; c < nrhs; ++c) std::swap(B[k * nrhs + c], B[piv[k] * nrhs + c]);
    for (int i = 1; i < n; ++i)
        for (int k = 0; k < i; ++k) {
            const double f = LU[i * n + k];
            if (f == 0.0) continue;
            for (int c = 0; c < nrhs; ++c) B[i * nrhs + c] -= f * B[k * nrhs + c];
        }
    for (int i = n - 1; i >= 0; --i) {
        const double inv = 1.0 / LU[i * n + i];
        for (int c = 0; c < nrhs; ++c) {
            double s = B[i * nrhs + c];
            for (int j = i + 1; j < n; ++j) s -= LU[i * n + j] * B[j * nrhs + c];
            B[i * nrhs + c] = s * inv;
        }
    }
}

double null_vector(double* A, int n, double* v, double& second) {
    int colp[kDenseMax];
    for (int j = 0; j < n; ++j) colp[j] = j;
    double first = 0.0;
    double piv_abs[kDenseMax];
    for (int k = 0; k < n; ++k) {
        int pi = k, pj = k;
        double best = -1.0;
        for (int i = k; i < n; ++i)
            for (int j = k; j < n; ++j) {
                const double a = std::fabs(A[i * n + j]);
                if (a > best) {
                    best = a;
                    pi = i;
                    pj = j;
                }
            }
        if (pi != k)
            for (int j = 0; j < n; ++j) std::swap(A[k * n + j], A[pi * n + j]);
        if (pj != k) {
            for (int i = 0; i < n; ++i) std::swap(A[i * n + k], A[i * n + pj]);
            std::swap(colp[k], colp[pj]);
        }
        piv_abs[k] = best;
        if (k == 0) first = best;
        if (best == 0.0 || k == n - 1) continue;
        const double inv = 1.0 / A[k * n + k];
        for (int i = k + 1; i < n; ++i) {
            const double f = A[i * n + k] * inv;
            A[i * n + k] = f;
            for (int j = k + 1; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
        }
    }
    // U y = 0 with y_{n−1} = 1 (U's last pivot taken as zero)
    double y[kDenseMax];
    y[n - 1] = 1.0;
    for (int i = n - 2; i >= 0; --i) {
        double s = 0.0;
        for (int j = i + 1; j < n; ++j) s -= A[i * n + j] * y[j];
        y[i] = A[i * n + i] != 0.0 ? s / A[i * n + i] : 0.0;
    }
    double nn = 0.0;
    for (int i = 0; i < n; ++i) nn += y[i] * y[i];
    nn = 1.0 / std::sqrt(nn);
    for (int i = 0; i < n; ++i) v[colp[i]] = y[i] * nn;
    if (first == 0.0) {
        second = 0.0;
        return 0.0;
    }
    second = n >= 2 ? piv_abs[n - 2] / first : 0.0;
    return piv_abs[n - 1] / first;
}

namespace {
void balance(double* a, int n) {
    const double radix = 2.0, sqrdx = radix * radix;
    bool done = false;
    while (!done) {
        done = true;
        for (int i = 0; i < n; ++i) {
            double r = 0.0, c = 0.0;
            for (int j = 0; j < n; ++j)
                if (j != i) {
                    c += std::fabs(a[j * n + i]);
                    r += std::fabs(a[i * n + j]);
                }
            if (c != 0.0 && r != 0.0) {
                double g = r / radix, f = 1.0;
                const double s = c + r;
                while (c < g) {
                    f *= radix;
                    c *= sqrdx;
                }
                g = r * radix;
                while (c > g) {
                    f /= radix;
                    c /= sqrdx;
                }
                if ((c + r) / f < 0.95 * s) {
                    done = false;
                    g = 1.0 / f;
                    for (int j = 0; j < n; ++j) a[i * n + j] *= g;
                    for (int j = 0; j < n; ++j) a[j * n + i] *= f;
                }
            }
        }
    }
}

// reduction to upper Hessenberg form by stabilised elementary similarity transforms
void elmhes(double* a, int n) {
    for (int m = 1; m < n - 1; ++m) {
        double x = 0.0;
        int i = m;
        for (int j = m; j < n; ++j)
            if (std::fabs(a[j * n + m - 1]) > std::fabs(x)) {
                x = a[j * n + m - 1];
                i = j;
            }
        if (i != m) {
            for (int j = m - 1; j < n; ++j) std::swap(a[i * n + j], a[m * n + j]);
            for (int j = 0; j < n; ++j) std::swap(a[j * n + i], a[j * n + m]);
        }
        if (x != 0.0) {
            for (i = m + 1; i < n; ++i) {
                double y = a[i * n + m - 1];
                if (y != 0.0) {
                    y /= x;
                    a[i * n + m - 1] = y;
                    for (int j = m; j < n; ++j) a[i * n + j] -= y * a[m * n + j];
                    for (int j = 0; j < n; ++j) a[j * n + m] += y * a[j * n + i];
                }
            }
        }
    }
    for (int i = 2; i < n; ++i)
        for (int j = 0; j < i - 1; ++j) a[i * n + j] = 0.0;
}

// eigenvalues of an upper Hessenberg matrix (Francis double-shift QR)
bool hqr(double* a, int n, double* wr, double* wi) {
    auto A = [a, n](int i, int j) -> double& { return a[i * n + j]; };
    double anorm = 0.0;
    for (int i = 0; i < n; ++i)
        for (int j = std::max(i - 1, 0); j < n; ++j) anorm += std::fabs(A(i, j));
    int nn = n - 1;
    double t = 0.0;
    int l = 0;
    while (nn >= 0) {
        int its = 0;
        do {
            for (l = nn; l > 0; --l) {
                double s = std::fabs(A(l - 1, l - 1)) + std::fabs(A(l, l));
                if (s == 0.0) s = anorm;
                if (std::fabs(A(l, l - 1)) <= kEpsD * s) {
                    A(l, l - 1) = 0.0;
                    break;
                }
            }
            double x = A(nn, nn);
            if (l == nn) {
                wr[nn] = x + t;
                wi[nn--] = 0.0;
            } else {
                double y = A(nn - 1, nn - 1);
                double w = A(nn, nn - 1) * A(nn - 1, nn);
                if (l == nn - 1) {
                    const double p = 0.5 * (y - x);
                    const double q = p * p + w;
                    double z = std::sqrt(std::fabs(q));
                    x += t;
                    if (q >= 0.0) {
                        z = p + sign_of(z, p);
                        wr[nn - 1] = wr[nn] = x + z;
                        if (z != 0.0) wr[nn] = x - w / z;
                        wi[nn - 1] = wi[nn] = 0.0;
                    } else {
                        wr[nn - 1] = wr[nn] = x + p;
                        wi[nn - 1] = z;
                        wi[nn] = -z;
                    }
                    nn -= 2;
                } else {
                    if (its == 60) return false;
                    if (its == 10 || its == 20 || its == 40) {
                        t += x;
                        for (int i = 0; i <= nn; ++i) A(i, i) -= x;
                        const double s = std::fabs(A(nn, nn - 1)) + std::fabs(A(nn - 1, nn - 2));
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }
                    ++its;
                    int m;
                    double p = 0.0, q = 0.0, r = 0.0, z;
                    for (m = nn - 2; m >= l; --m) {
                        z = A(m, m);
                        r = x - z;
                        double s = y - z;
                        p = (r * s - w) / A(m + 1, m) + A(m, m + 1);
                        q = A(m + 1, m + 1) - z - r - s;
                        r = A(m + 2, m + 1);
                        s = std::fabs(p) + std::fabs(q) + std::fabs(r);
                        p /= s;
                        q /= s;
                        r /= s;
                        if (m == l) break;
                        const double u = std::fabs(A(m, m - 1)) * (std::fabs(q) + std::fabs(r));
                        const double v = std::fabs(p) * (std::fabs(A(m - 1, m - 1)) + std::fabs(z) + std::fabs(A(m + 1, m + 1)));
                        if (u <= kEpsD * v) break;
                    }
                    for (int i = m; i < nn - 1; ++i) {
                        A(i + 2, i) = 0.0;
                        if (i != m) A(i + 2, i - 1) = 0.0;
                    }
                    for (int k = m; k < nn; ++k) {
                        if (k != m) {
                            p = A(k, k - 1);
                            q = A(k + 1, k - 1);
                            r = 0.0;
                            if (k + 1 != nn) r = A(k + 2, k - 1);
                            if ((x = std::fabs(p) + std::fabs(q) + std::fabs(r)) != 0.0) {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        const double s = sign_of(std::sqrt(p * p + q * q + r * r), p);
                        if (s != 0.0) {
                            if (k == m) {
                                if (l != m) A(k, k - 1) = -A(k, k - 1);
                            } else {
                                A(k, k - 1) = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            for (int j = k; j <= nn; ++j) {
                                p = A(k, j) + q * A(k + 1, j);
                                if (k + 1 != nn) {
                                    p += r * A(k + 2, j);
                                    A(k + 2, j) -= p * z;
                                }
                                A(k + 1, j) -= p * y;
                                A(k, j) -= p * x;
                            }
                            const int mmin = nn < k + 3 ? nn : k + 3;
                            for (int i = l; i <= mmin; ++i) {
                                p = x * A(i, k) + y * A(i, k + 1);
                                if (k + 1 != nn) {
                                    p += z * A(i, k + 2);
                                    A(i, k + 2) -= p * r;
                                }
                                A(i, k + 1) -= p * q;
                                A(i, k) -= p;
                            }
                        }
                    }
                }
            }
        } while (l + 1 < nn);
    }
    return true;
}
}  // namespace

bool eigenvalues(double* A, int n, double* wr, double* wi) {
    for (int i = 0; i < n * n; ++i)
        if (!std::isfinite(A[i])) return false;
    balance(A, n);
    elmhes(A, n);
    return hqr(A, n, wr, wi);
}

}  // namespace offsetik::dense
