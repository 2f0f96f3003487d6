"""The C source of the MPC's compiled period (:mod:`.mpc_native`) and its structures.

The structures the C code and ctypes share are declared once, as lists of (name, C
type, meaning): :func:`c_struct` writes the C declaration and :func:`ctypes_fields`
the ctypes one from the same list, so the two cannot drift apart. The C text is built
by :func:`swarmdes.foundation.native_build.load_optional` with IEEE-exact flags; its
operations mirror the NumPy path of
:class:`~swarmdes.sim.controllers.mpc.MPCController` (see :mod:`.mpc_native`).
"""

from __future__ import annotations

import ctypes
from typing import Any

from .daqp_native import DAQP_C

__all__ = ["GROUP_FIELDS", "PERIOD_FIELDS", "PERIOD_C", "MAX_HORIZON", "c_struct", "ctypes_fields"]

#: The horizon the kernel's stack buffers allow (MPCConfig.horizon is 20 by default).
MAX_HORIZON = 256

#: The C structures, declared once here for both C and ctypes: (name, C type, what).
GROUP_FIELDS: list[tuple[str, str, str]] = [
    ("m", "int32_t", "instances (drone, axis) of the group"),
    ("nx", "int32_t", "rows of x: 3, or 4 with the lag state"),
    ("plain", "int32_t", "the undamped double integrator (no velocity offset)"),
    ("lagged", "int32_t", "x has the row a_hat"),
    ("nfail", "int32_t", "instances the last period handed to the solver"),
    ("fallback", "int32_t", "a solve failed: the clipped LQR plan for all"),
    ("error_instance", "int32_t", "the instance whose DAQP setup failed"),
    ("error_flag", "int32_t", "its exit flag (0: none)"),
    ("cols", "const int32_t *", "(m) column of each instance among the 3N"),
    ("free_", "const double *", "(2n, nx) [K; V]: unconstrained plan, velocities"),
    ("free_t", "const double *", "(nx, 2n) its transpose"),
    ("ggain", "const double *", "(n, nx) gradient gain G"),
    ("voff", "const double *", "(n, nx) velocity offset D"),
    ("cons", "const double *", "(n, n) velocity changes A"),
    ("c_acc", "const double *", "(m) the shortcut's box: centre of the acceleration rows"),
    ("r_acc", "const double *", "(m) their radius"),
    ("r_speed", "const double *", "(m) the speed rows' radius (centre 0)"),
    ("vmax", "const double *", "(m) speed limit"),
    ("neg_vmax", "const double *", "(m) its negative"),
    ("b_lo", "const double *", "(n, m) dv_lo (plain) or reach_lo"),
    ("b_hi", "const double *", "(n, m) dv_hi (plain) or reach_hi"),
    ("lower", "const double *", "(m) acceleration box"),
    ("upper", "const double *", "(m)"),
    ("hess", "const double *", "(n, n) H, for DAQP"),
    ("x", "double *", "(nx, m) states"),
    ("rows_g", "double *", "(m, n) gradients"),
    ("rows_upper", "double *", "(m, 2n) box, then speed rows"),
    ("rows_lower", "double *", "(m, 2n)"),
    ("sol", "double *", "(m, n) plans of the failing instances, in order"),
    ("fail", "int32_t *", "(m) failing instances, ascending"),
    ("violation", "double", "largest violation of the solved plans"),
    ("iterations", "int64_t", "DAQP iterations (called from C)"),
    ("failures", "int64_t", "DAQP solves that failed twice"),
    ("settings", "DqSettings", "DAQP's settings of every instance"),
    ("problems", "DqProblem *", "(m) DAQP's problems, pointing at the rows"),
    ("works", "DqWorkspace **", "(m) workspaces, NULL until first solved"),
]
PERIOD_FIELDS: list[tuple[str, str, str]] = [
    ("n_drones", "int32_t", "N"),
    ("horizon", "int32_t", "n"),
    ("n_groups", "int32_t", "1 or 2"),
    ("shortcut", "int32_t", "test the unconstrained optimum first"),
    ("has_vref", "int32_t", "vref holds velocity setpoints"),
    ("fused", "int32_t", "products with fused multiply-adds"),
    ("use_daqp", "int32_t", "solve from C (api)"),
    ("used_qp", "int32_t", "out: a QP was solved"),
    ("n_instances", "int32_t", "out: instances handed to the solver"),
    ("simd", "int32_t", "the shortcut's test with AVX2 (fused only)"),
    ("pos", "const double *", "(N, 3) positions"),
    ("sp", "const double *", "(N, 3) position setpoints"),
    ("vel", "const double *", "(N, 3) velocities"),
    ("vref", "const double *", "(N, 3) velocity setpoints"),
    ("a_hat", "const double *", "(N, 3) the lag state"),
    ("plan", "double *", "(horizon, 3N) out: the plans"),
    ("violation", "double", "out: largest violation"),
    ("api", "DqApi", "DAQP's functions"),
    ("groups", "MpcGroup[2]", ""),
]


def c_struct(name: str, fields: list[tuple[str, str, str]]) -> str:
    """The C ``typedef struct {...} name;`` of ``fields`` (``T[2]``: an array of two)."""
    lines = []
    for field, ctype, what in fields:
        decl = f"{ctype[:-3]} {field}[2]" if ctype.endswith("[2]") else f"{ctype} {field}"
        lines.append(f"    {decl};" + (f"  /* {what} */" if what else ""))
    return "typedef struct {\n" + "\n".join(lines) + f"\n}} {name};\n"


SCALARS = {"int32_t": ctypes.c_int32, "int64_t": ctypes.c_int64, "double": ctypes.c_double}


def ctypes_fields(
    fields: list[tuple[str, str, str]], nested: dict[str, Any]
) -> list[tuple[str, Any]]:
    """The ctypes ``_fields_`` of ``fields``: pointers as ``c_void_p``, the fixed-width
    scalars as theirs, other C types (structures) from ``nested``."""
    out: list[tuple[str, Any]] = []
    for field, ctype, _ in fields:
        if ctype.endswith("*"):
            out.append((field, ctypes.c_void_p))
        elif ctype.endswith("[2]"):
            out.append((field, nested[ctype[:-3]] * 2))
        else:
            out.append((field, SCALARS.get(ctype) or nested[ctype]))
    return out


PERIOD_C = (
    r"""
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
"""
    + DAQP_C
    + c_struct("MpcGroup", GROUP_FIELDS)
    + c_struct("MpcPeriod", PERIOD_FIELDS)
    + r"""
#define MAX_HORIZON 256

/* NumPy's minimum and maximum (NaN propagates). */
static double mn(double a, double b) { return (a <= b || a != a) ? a : b; }
static double mx(double a, double b) { return (a >= b || a != a) ? a : b; }

/* out[i * os] = sum_k a[i, k] b[k * ldb] for i < r: a K-term inner product per row, in
   order k = 0..K-1 from 0, either as BLAS's FMA kernels do (fused) or as multiply-then-
   add; K = 3 and 4 (the states) unrolled, the column's entries loaded once. */
static void col_plain(const double *a, int r, int K, const double *b, int ldb,
                      double *out, int os) {
    if (K == 3) {
        const double b0 = b[0], b1 = b[ldb], b2 = b[2 * ldb];
        for (int i = 0; i < r; i++, a += 3)
            out[i * os] = ((0.0 + a[0] * b0) + a[1] * b1) + a[2] * b2;
        return;
    }
    if (K == 4) {
        const double b0 = b[0], b1 = b[ldb], b2 = b[2 * ldb], b3 = b[3 * ldb];
        for (int i = 0; i < r; i++, a += 4)
            out[i * os] = (((0.0 + a[0] * b0) + a[1] * b1) + a[2] * b2) + a[3] * b3;
        return;
    }
    for (int i = 0; i < r; i++) {
        double acc = 0.0;
        for (int k = 0; k < K; k++) acc = acc + a[i * K + k] * b[k * ldb];
        out[i * os] = acc;
    }
}
#if defined(__x86_64__) || defined(__i386__)
#define HAVE_FUSED 1
#define FUSED_TARGET __attribute__((target("fma")))
int swarmdes_mpc_has_fma(void) { __builtin_cpu_init(); return __builtin_cpu_supports("fma") != 0; }
#elif defined(__aarch64__)
#define HAVE_FUSED 1
#define FUSED_TARGET
int swarmdes_mpc_has_fma(void) { return 1; }
#else
#define HAVE_FUSED 0
int swarmdes_mpc_has_fma(void) { return 0; }
#endif
#if HAVE_FUSED
#define FMA __builtin_fma
FUSED_TARGET static void col_fused(const double *a, int r, int K, const double *b, int ldb,
                                   double *out, int os) {
    if (K == 3) {
        const double b0 = b[0], b1 = b[ldb], b2 = b[2 * ldb];
        for (int i = 0; i < r; i++, a += 3)
            out[i * os] = FMA(a[2], b2, FMA(a[1], b1, FMA(a[0], b0, 0.0)));
        return;
    }
    if (K == 4) {
        const double b0 = b[0], b1 = b[ldb], b2 = b[2 * ldb], b3 = b[3 * ldb];
        for (int i = 0; i < r; i++, a += 4)
            out[i * os] = FMA(a[3], b3, FMA(a[2], b2, FMA(a[1], b1, FMA(a[0], b0, 0.0))));
        return;
    }
    for (int i = 0; i < r; i++) {
        double acc = 0.0;
        for (int k = 0; k < K; k++) acc = FMA(a[i * K + k], b[k * ldb], acc);
        out[i * os] = acc;
    }
}
#endif
static void col(int fused, const double *a, int r, int K, const double *b, int ldb,
                double *out, int os) {
#if HAVE_FUSED
    if (fused) { col_fused(a, r, K, b, ldb, out, os); return; }
#endif
    col_plain(a, r, K, b, ldb, out, os);
}

/* The shortcut's test of instance j: 1 if its unconstrained plan u* = K x (into u) or
   the velocities V x leave the box (|y - centre| > radius; the speed rows' centre is
   0), in the products' two modes. */
#define MAC_PLAIN(a, b, acc) ((acc) + (a) * (b))
#define MAC_FUSED(a, b, acc) __builtin_fma((a), (b), (acc))
#define DOT(MAC, r, K, b0, b1, b2, b3)                                                \
    ((K) == 3 ? MAC(r[2], b2, MAC(r[1], b1, MAC(r[0], b0, 0.0)))                      \
              : MAC(r[3], b3, MAC(r[2], b2, MAC(r[1], b1, MAC(r[0], b0, 0.0)))))
#define DEFINE_TEST(NAME, ATTR, MAC)                                                  \
    ATTR static int NAME(const MpcGroup *g, int n, int j, double *u) {                \
        const int m = g->m, K = g->nx;                                                \
        const double *x = g->x + j, *r = g->free_;                                    \
        const double b0 = x[0], b1 = x[m], b2 = x[2 * m], b3 = K > 3 ? x[3 * m] : 0.0; \
        const double c = g->c_acc[j], ra = g->r_acc[j], rs = g->r_speed[j];           \
        for (int i = 0; i < n; i++, r += K) {                                         \
            u[i] = DOT(MAC, r, K, b0, b1, b2, b3);                                    \
            if (fabs(u[i] - c) > ra) return 1;                                        \
        }                                                                             \
        for (int i = 0; i < n; i++, r += K)                                           \
            if (fabs(DOT(MAC, r, K, b0, b1, b2, b3)) > rs) return 1;                  \
        return 0;                                                                     \
    }
DEFINE_TEST(test_plain, , MAC_PLAIN)
#if HAVE_FUSED
DEFINE_TEST(test_fused, FUSED_TARGET, MAC_FUSED)
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#define HAVE_SIMD 1
int swarmdes_mpc_has_avx2(void) {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
/* test_fused four rows at a time (the same fused chain in every lane; the rows past a
   multiple of 4 in scalar code). */
__attribute__((target("avx2,fma")))
static int test_avx2(const MpcGroup *g, int n, int j, double *u) {
    const int m = g->m, K = g->nx, n2 = 2 * n;
    const double *x = g->x + j, *t = g->free_t;
    const __m256d b0 = _mm256_set1_pd(x[0]), b1 = _mm256_set1_pd(x[m]);
    const __m256d b2 = _mm256_set1_pd(x[2 * m]);
    const __m256d b3 = _mm256_set1_pd(K > 3 ? x[3 * m] : 0.0);
    const __m256d sign = _mm256_set1_pd(-0.0), zero = _mm256_setzero_pd();
    const double cs = g->c_acc[j], ras = g->r_acc[j], rss = g->r_speed[j];
    const __m256d c = _mm256_set1_pd(cs), ra = _mm256_set1_pd(ras), rs = _mm256_set1_pd(rss);
    for (int part = 0; part < 2; part++) {
        const int lo = part * n, hi = lo + n;
        int i = lo;
        for (; i + 4 <= hi; i += 4) {
            __m256d y = _mm256_fmadd_pd(_mm256_loadu_pd(t + i), b0, zero);
            y = _mm256_fmadd_pd(_mm256_loadu_pd(t + n2 + i), b1, y);
            y = _mm256_fmadd_pd(_mm256_loadu_pd(t + 2 * n2 + i), b2, y);
            if (K > 3) y = _mm256_fmadd_pd(_mm256_loadu_pd(t + 3 * n2 + i), b3, y);
            __m256d out;
            if (part == 0) {
                _mm256_storeu_pd(u + i, y);
                out = _mm256_cmp_pd(_mm256_andnot_pd(sign, _mm256_sub_pd(y, c)), ra, _CMP_GT_OQ);
            } else {
                out = _mm256_cmp_pd(_mm256_andnot_pd(sign, y), rs, _CMP_GT_OQ);
            }
            if (_mm256_movemask_pd(out)) return 1;
        }
        for (; i < hi; i++) {
            double y = __builtin_fma(t[i], x[0], 0.0);
            y = __builtin_fma(t[n2 + i], x[m], y);
            y = __builtin_fma(t[2 * n2 + i], x[2 * m], y);
            if (K > 3) y = __builtin_fma(t[3 * n2 + i], x[3 * m], y);
            if (part == 0) {
                u[i] = y;
                if (fabs(y - cs) > ras) return 1;
            } else if (fabs(y) > rss) {
                return 1;
            }
        }
    }
    return 0;
}
#else
#define HAVE_SIMD 0
int swarmdes_mpc_has_avx2(void) { return 0; }
#endif

static int test(const MpcPeriod *p, const MpcGroup *g, int n, int j, double *u) {
#if HAVE_SIMD
    if (p->simd) return test_avx2(g, n, j, u);
#endif
#if HAVE_FUSED
    if (p->fused) return test_fused(g, n, j, u);
#endif
    return test_plain(g, n, j, u);
}

/* The probe: out (r, m) = a (r, K) @ b (K, m) as the kernel computes it. */
void swarmdes_mpc_product(int fused, const double *a, int r, int K, const double *b, int m,
                          double *out) {
    for (int j = 0; j < m; j++) col(fused, a, r, K, b + j, m, out + j, m);
}

/* Gradient and relaxed speed bounds of instance j into its DAQP rows. */
static void bounds(const MpcPeriod *p, MpcGroup *g, int j) {
    const int n = p->horizon, m = g->m, nx = g->nx;
    double *rg = g->rows_g + j * n;
    double *lba = g->rows_lower + j * 2 * n + n, *uba = g->rows_upper + j * 2 * n + n;
    const double v = g->x[m + j];
    col(p->fused, g->ggain, n, nx, g->x + j, m, rg, 1);
    if (g->plain) {
        for (int i = 0; i < n; i++) {
            lba[i] = mn(g->neg_vmax[j], v + g->b_hi[i * m + j]) - v;
            uba[i] = mx(g->vmax[j], v + g->b_lo[i * m + j]) - v;
        }
    } else {
        double off[MAX_HORIZON];
        col(p->fused, g->voff, n, nx, g->x + j, m, off, 1);
        const double lo = g->neg_vmax[j] - v, hi = g->vmax[j] - v;
        for (int i = 0; i < n; i++) {
            lba[i] = mn(lo, g->b_hi[i * m + j] + off[i]) - off[i];
            uba[i] = mx(hi, g->b_lo[i * m + j] + off[i]) - off[i];
        }
    }
}

/* States, the shortcut's test and the failing instances' QP data; returns how many
   instances fail (all groups). */
int swarmdes_mpc_prepare(MpcPeriod *p) {
    const int n = p->horizon, n3 = 3 * p->n_drones;
    int total = 0;
    for (int q = 0; q < p->n_groups; q++) {
        MpcGroup *g = &p->groups[q];
        const int m = g->m;
        double *x = g->x;
        for (int j = 0; j < m; j++) {
            const int c = g->cols[j];
            x[j] = p->pos[c] - p->sp[c];
            x[m + j] = p->vel[c];
            x[2 * m + j] = p->has_vref ? p->vref[c] : 0.0;
            if (g->lagged) x[3 * m + j] = p->a_hat[c];
        }
        g->nfail = 0;
        g->fallback = 0;
        g->violation = 0.0;
        for (int j = 0; j < m; j++) {
            double u[MAX_HORIZON];
            const int failing = p->shortcut ? test(p, g, n, j, u) : 1;
            if (!failing)
                for (int i = 0; i < n; i++) p->plan[i * n3 + g->cols[j]] = u[i];
            if (failing) {
                g->fail[g->nfail++] = j;
                bounds(p, g, j);
            }
        }
        total += g->nfail;
    }
    p->n_instances = total;
    return total;
}

/* After the solves: the violation check, the clip and the plans. */
void swarmdes_mpc_finish(MpcPeriod *p) {
    const int n = p->horizon, n3 = 3 * p->n_drones;
    p->used_qp = 0;
    p->violation = 0.0;
    for (int q = 0; q < p->n_groups; q++) {
        MpcGroup *g = &p->groups[q];
        const int m = g->m, nx = g->nx;
        int count = g->nfail;
        if (!count) continue;
        p->used_qp = 1;
        int finite = 1;
        for (int k = 0; k < count * n && finite; k++) finite = isfinite(g->sol[k]);
        if (!finite) {
            /* a failed solve: the clipped LQR plan for every instance of the group */
            g->fallback = 1;
            int next = 0;
            for (int j = 0; j < m; j++) {
                if (next < count && g->fail[next] == j) next++;
                else bounds(p, g, j);
            }
            count = m;
            for (int j = 0; j < m; j++) {
                g->fail[j] = j;
                col(p->fused, g->free_, n, nx, g->x + j, m, g->sol + j * n, 1);
            }
        }
        double box = 0.0, speed = -INFINITY;
        for (int k = 0; k < count; k++) {
            const int j = g->fail[k];
            double *s = g->sol + k * n;
            const double *lba = g->rows_lower + j * 2 * n + n, *uba = g->rows_upper + j * 2 * n + n;
            double dv[MAX_HORIZON];
            col(p->fused, g->cons, n, n, s, 1, dv, 1);
            for (int i = 0; i < n; i++) {
                const double c = mn(mx(s[i], g->lower[j]), g->upper[j]);
                const double d = fabs(c - s[i]);
                box = mx(box, d);
                speed = mx(speed, mx(lba[i] - dv[i], dv[i] - uba[i]));
                p->plan[i * n3 + g->cols[j]] = c;
            }
        }
        double v = box > speed ? box : speed;
        g->violation = v > 0.0 ? v : 0.0;
        if (g->violation > p->violation) p->violation = g->violation;
    }
}

/* The failing instances of every group, each from its last active set (a failed hot
   start is retried from scratch; a second failure gives NaN). 0, or a setup error. */
static int solve_failing(MpcPeriod *p) {
    const int n = p->horizon;
    for (int q = 0; q < p->n_groups; q++) {
        MpcGroup *g = &p->groups[q];
        for (int k = 0; k < g->nfail; k++) {
            const int j = g->fail[k];
            double *out = g->sol + k * n;
            DqProblem *qp = &g->problems[j];
            int e = 0, flag;
            if (!g->works[j]) e = dq_setup(&p->api, &g->works[j], qp, &g->settings);
            else p->api.update(DAQP_UPDATE_V | DAQP_UPDATE_D, g->works[j], qp);
            if (e < 0) goto setup_failed;
            flag = dq_solve(&p->api, g->works[j], out, &g->iterations);
            if (flag < 1) {
                if ((e = dq_setup(&p->api, &g->works[j], qp, &g->settings)) < 0) goto setup_failed;
                flag = dq_solve(&p->api, g->works[j], out, &g->iterations);
            }
            if (flag < 1) {
                g->failures++;
                for (int i = 0; i < n; i++) out[i] = NAN;
            }
            continue;
        setup_failed:
            g->error_instance = j;
            g->error_flag = e;
            return -1;
        }
    }
    return 0;
}

/* A whole period with DAQP called from C: the instances solved, or -1 (a setup error,
   in the group). */
int swarmdes_mpc_period(MpcPeriod *p) {
    if (swarmdes_mpc_prepare(p) && p->use_daqp && solve_failing(p) < 0) return -1;
    swarmdes_mpc_finish(p);
    return p->n_instances;
}

/* Free every DAQP workspace of the kernel. */
void swarmdes_mpc_release(MpcPeriod *p) {
    for (int q = 0; q < p->n_groups; q++) {
        MpcGroup *g = &p->groups[q];
        if (!g->works) continue;
        for (int j = 0; j < g->m; j++)
            if (g->works[j]) { dq_release(&p->api, g->works[j]); g->works[j] = NULL; }
    }
}
"""
)
assert f"#define MAX_HORIZON {MAX_HORIZON}" in PERIOD_C
