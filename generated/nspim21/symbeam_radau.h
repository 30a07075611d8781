/* symbeam_radau.h: a variable-step Radau IIA integrator (3 stages, order 5) for the DAEs that
 * symbeam generates, in plain C (needs only libm).
 *
 * The DAE is semi-explicit of index 1, as CasADi's integrators take it:
 *
 *     x' = ode(t, x, z, p),     0 = alg(t, x, z, p),
 *
 * given as CasADi-generated functions: dae(t, x, z, p, u) -> (ode, alg, quad, zero) and its
 * Jacobian jac_dae(t, x, z, p, u, out_ode, out_alg, out_quad, out_zero) -> blocks
 * jac_<out>_<in> (column-compressed). The method is Hairer & Wanner's RADAU5 (Solving
 * Ordinary Differential Equations II, IV.8): simplified Newton iterations with the Jacobian
 * and the factorisations reused across steps, the stage system split by the eigenvalues of
 * the Runge-Kutta matrix into one real and one complex system of the DAE's size, the
 * embedded error estimate, Gustafsson's predictive step-size control and dense output of
 * order 3. The Newton matrices are factorised by a sparse LU of a fixed pattern: the
 * states first, then the algebraic variables in the DAE's own (banded) order, so that the
 * factors hold the hub-bordered banded pattern of M(q) and the Jacobians of the forces.
 *
 * Usage (see symbeam's generated/main.c):
 *
 *     sb_model m = SYMBEAM_MODEL;                        // from the model's generated header
 *     sb_options o = sb_default_options(rtol, atol);    // atol: NX + NZ values
 *     sb_radau* s = sb_radau_new(&m, &o);
 *     sb_radau_init(s, 0.0, t_end, x0, NULL, p);        // NULL: z0 solved from alg = 0
 *     for (k = 1; k <= n; ++k) sb_radau_advance(s, k * dt, x, z);
 *     sb_radau_free(s);
 *
 * Build with -DSYMBEAM_FLOAT to call float model functions (casadi_real float); the
 * integrator itself computes in double.
 */
#ifndef SYMBEAM_RADAU_H
#define SYMBEAM_RADAU_H

#ifdef SYMBEAM_FLOAT
#define casadi_real float
#endif
#ifndef casadi_real
#define casadi_real double
#endif
#ifndef casadi_int
#define casadi_int long long int
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* The calling convention of CasADi's generated functions. */
typedef int (*sb_eval_t)(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
typedef int (*sb_work_t)(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);
typedef const casadi_int* (*sb_sparsity_t)(casadi_int i);

/* The model: the generated dae, jac_dae and (optional, for sb_radau_tip) readout, and the
 * sizes of x, z and p. symbeam's generated headers define SYMBEAM_MODEL, its initialiser. */
typedef struct {
  sb_eval_t dae;
  sb_work_t dae_work;
  sb_eval_t jac;
  sb_work_t jac_work;
  sb_sparsity_t jac_sparsity_out;
  sb_eval_t readout;      /* readout(t, x, z, p) -> (q, qd, torque, tip_ux, tip_uy, tip_vy, ...) */
  sb_work_t readout_work;
  int nx, nz, np;
} sb_model;

typedef struct {
  double rtol;            /* relative tolerance */
  const double* atol;     /* nx + nz absolute tolerances: the states', then the algebraic variables' */
  double h0;              /* first step (s); 0: 1e-6 */
  double hmax;            /* largest step (s); 0: no limit */
  long max_steps;         /* steps allowed in one sb_radau_advance; 0: 100000 */
  int algebraic_error;    /* 1: the algebraic variables enter the error test too (0: states only) */
  int radau5_tolerances;  /* 1: RADAU5's mapping rtol -> 0.1 rtol^(2/3) (atol in proportion) */
  double jacobian_reuse;  /* RADAU5's THET: a new Jacobian after a step whose Newton iterations
                             contracted more slowly than this (0: 0.001) */
  double newton_tolerance;/* RADAU5's FNEWT, the Newton iterations' stop in units of the error
                             test (0: max(10 uround / rtol, min(0.03, sqrt(rtol)))) */
  int zero_start;         /* 1: Newton iterations from zero stage increments, not extrapolated */
} sb_options;

typedef struct {
  long steps, accepted, rejected, fevals, jevals, factorisations, solves, newton;
  long slow, diverged;    /* attempts abandoned: Newton too slow (a smaller step), not converging */
  long size, matrix_nnz, factor_nnz;   /* the Newton matrix: its order, its entries, those of its LU factors */
} sb_stats;

typedef struct sb_radau sb_radau;

/* Status codes (sb_radau_message gives their text). */
enum {
  SB_OK = 0,
  SB_ERR_MEMORY = -1,       /* out of memory */
  SB_ERR_MODEL = -2,        /* a model function returned an error, or non-finite values */
  SB_ERR_TOO_MUCH_WORK = -3,/* max_steps taken */
  SB_ERR_STEP_SMALL = -4,   /* the step size fell below the roundoff of t */
  SB_ERR_SINGULAR = -5,     /* the Newton matrix stayed singular */
  SB_ERR_INIT = -6,         /* no consistent algebraic variables found at the start */
  SB_ERR_INPUT = -7         /* t_out before the last output or after t_end, or bad sizes */
};

/* The options symbeam uses (below their fields' own zero defaults: see symbeam_radau.c). */
sb_options sb_default_options(double rtol, const double* atol);
sb_radau* sb_radau_new(const sb_model* model, const sb_options* options);
/* Start at t0 from x0 (and z0, or NULL to solve alg(t0, x0, z, p) = 0 for z by Newton),
 * integrating up to t_end at most. p (np values) is copied. */
int sb_radau_init(sb_radau* s, double t0, double t_end, const double* x0, const double* z0, const double* p);
/* Integrate to t_out (t0 <= t_out <= t_end, not before the last t_out) and write x(t_out) and
 * z(t_out) (either may be NULL), by the collocation polynomial between steps. */
int sb_radau_advance(sb_radau* s, double t_out, double* x, double* z);
/* sb_radau_advance through t_out[0 .. n_out - 1], writing row k of x_out (n_out x nx) and of
 * z_out (n_out x nz); *done: the rows written (all of them unless the status is an error). */
int sb_radau_outputs(sb_radau* s, int n_out, const double* t_out, double* x_out, double* z_out, int* done);
double sb_radau_time(const sb_radau* s);          /* the end of the last step */
/* The tip's motion at (t, x, z) by the model's readout: u_x, u_y (m) and du_y/dt (m/s) in the
 * floating frame (any pointer may be NULL). */
int sb_radau_tip(sb_radau* s, double t, const double* x, const double* z, double* ux, double* uy, double* vy);
/* The readout's scalar output k (k >= 2, after q and qd; SYMBEAM_CHANNEL_<NAME> of the model's
 * _radau.h names them: SYMBEAM_CHANNEL_TIP_UZ of a 3-D model, say) at (t, x, z). */
int sb_radau_output(sb_radau* s, double t, const double* x, const double* z, int k, double* value);
/* A generated function f at n points, in one loop: input i of point k at in[i] + k * in_step[i]
 * (in_step[i] = 0: the same for every point; in[i] NULL: zeros), output j at out[j] + k *
 * out_step[j] (NULL: not wanted); outputs are written as the function writes them (its
 * non-zeros). Returns 0, 1 + the first point whose evaluation failed, or -1 (bad sizes, memory). */
long sb_eval_points(sb_eval_t f, sb_work_t work, long n, int n_in, const casadi_real* const* in, const long* in_step,
                    int n_out, casadi_real* const* out, const long* out_step);
const sb_stats* sb_radau_stats(const sb_radau* s);
const char* sb_radau_message(int status);
void sb_radau_free(sb_radau* s);

#ifdef __cplusplus
}
#endif
#endif
