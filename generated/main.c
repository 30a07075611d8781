/* Standalone use of the generated C: the 21-node NS-PIM spin-up (Omega0 = 4 rad/s, Ts = 15 s)
 * integrated for 1 s with a fixed step, printing the tip deflection every 0.1 s.
 *
 * Scheme: the explicit form x' = F(t, x) is stiff (undamped axial modes up to ~2e4 rad/s), so an
 * explicit fixed-step method would need h < ~1e-4 s. We use the linearly implicit trapezoidal
 * rule (a one-stage Rosenbrock method, 2nd order, A-stable, no Newton iterations):
 *
 *     (I - h/2 J(t_n, x_n)) dx = h F(t_n + h/2, x_n),   x_{n+1} = x_n + dx,
 *
 * with J = dF/dx from the generated rhs_jac and a dense LU with partial pivoting, h = 1e-3 s.
 *
 * The parameters (beam, hub, drive: p[] in MODEL.h) default to SYMBEAM_P_DEFAULTS, the values
 * the sources were generated with; name=value arguments override them, e.g.
 *     ./spinup 1.0 1e-3 omega0=6 E=50e9
 * (one library for every value: the beam's length and the mesh are the only structural inputs).
 *
 * Build: make            (or: cc -O2 main.c MODEL_dae.c MODEL_jac.c -lm -o spinup)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include MODEL_HEADER

#define NX SYMBEAM_NX

typedef int (*casadi_fun)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);
typedef int (*casadi_work_fun)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);

/* Call a generated function with freshly sized work arrays (small, so allocate per call site). */
typedef struct { casadi_fun f; const casadi_real** arg; casadi_real** res; casadi_int* iw; casadi_real* w; } call_t;

static call_t make_call(casadi_fun f, casadi_work_fun work) {
  casadi_int n_arg, n_res, n_iw, n_w;
  call_t c;
  work(&n_arg, &n_res, &n_iw, &n_w);
  c.f = f;
  c.arg = calloc(n_arg, sizeof(casadi_real*));
  c.res = calloc(n_res, sizeof(casadi_real*));
  c.iw = calloc(n_iw > 0 ? n_iw : 1, sizeof(casadi_int));
  c.w = calloc(n_w > 0 ? n_w : 1, sizeof(casadi_real));
  return c;
}

/* Solve A y = b in place (A dense, row-major, n x n) by LU with partial pivoting. */
static int lu_solve(int n, double* A, double* b) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i) if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
    if (A[p * n + k] == 0.0) return 1;
    if (p != k) {
      for (int j = 0; j < n; ++j) { double t = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = t; }
      double t = b[k]; b[k] = b[p]; b[p] = t;
    }
    for (int i = k + 1; i < n; ++i) {
      double m = A[i * n + k] / A[k * n + k];
      if (m == 0.0) continue;
      for (int j = k; j < n; ++j) A[i * n + j] -= m * A[k * n + j];
      b[i] -= m * b[k];
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int j = i + 1; j < n; ++j) s -= A[i * n + j] * b[j];
    b[i] = s / A[i * n + i];
  }
  return 0;
}

int main(int argc, char** argv) {
  double t_end = argc > 1 ? atof(argv[1]) : 1.0;
  double h = argc > 2 ? atof(argv[2]) : 1e-3;
  static double x[NX], f[NX], J[NX * NX], A[NX * NX];
  double t = 0.0, th, ux, uy, vy;
  double p[SYMBEAM_NP] = SYMBEAM_P_DEFAULTS;
  static const char* names[SYMBEAM_NP] = SYMBEAM_P_NAMES;
  for (int a = 3; a < argc; ++a) {                   /* name=value: a parameter */
    const char* eq = strchr(argv[a], '=');
    int k = 0;
    while (eq && k < SYMBEAM_NP && (strncmp(argv[a], names[k], eq - argv[a]) || names[k][eq - argv[a]])) ++k;
    if (!eq || k == SYMBEAM_NP) { fprintf(stderr, "unknown parameter %s (name=value; see %s)\n", argv[a], MODEL_HEADER); return 1; }
    p[k] = atof(eq + 1);
  }
  call_t rhs_c = make_call(rhs, rhs_work), jac_c = make_call(rhs_jac, rhs_jac_work), tip_c = make_call(tip, tip_work);
  int steps = (int)floor(t_end / h + 0.5), every = (int)floor(0.1 / h + 0.5);
  memset(x, 0, sizeof x);                            /* at rest, hub angle 0 */
  printf("# t  tip_uy  tip_ux  (m)\n");
  for (int n = 0; n <= steps; ++n) {
    if (n % every == 0) {
      tip_c.arg[0] = &t; tip_c.arg[1] = x; tip_c.arg[2] = p;
      tip_c.res[0] = &ux; tip_c.res[1] = &uy; tip_c.res[2] = &vy;
      tip_c.f(tip_c.arg, tip_c.res, tip_c.iw, tip_c.w, 0);
      printf("%.4f %.12e %.12e\n", t, uy, ux);
    }
    if (n == steps) break;
    th = t + 0.5 * h;                                /* F at the midpoint time */
    rhs_c.arg[0] = &th; rhs_c.arg[1] = x; rhs_c.arg[2] = p; rhs_c.res[0] = f;
    if (rhs_c.f(rhs_c.arg, rhs_c.res, rhs_c.iw, rhs_c.w, 0)) return 2;
    jac_c.arg[0] = &t; jac_c.arg[1] = x; jac_c.arg[2] = p; jac_c.res[0] = J;
    if (jac_c.f(jac_c.arg, jac_c.res, jac_c.iw, jac_c.w, 0)) return 2;
    /* J is column-major (CasADi); A = I - h/2 J row-major */
    for (int i = 0; i < NX; ++i)
      for (int j = 0; j < NX; ++j) A[i * NX + j] = (i == j) - 0.5 * h * J[j * NX + i];
    for (int i = 0; i < NX; ++i) f[i] *= h;
    if (lu_solve(NX, A, f)) { fprintf(stderr, "singular matrix at t = %g\n", t); return 3; }
    for (int i = 0; i < NX; ++i) x[i] += f[i];
    t = (n + 1) * h;
  }
  return 0;
}
