/* symbeam_radau.c: Radau IIA (3 stages, order 5) for semi-explicit index-1 DAEs; see
 * symbeam_radau.h. The step follows Hairer & Wanner's RADAU5 (its constants, its Newton and
 * step-size control); the linear algebra is a sparse LU of a fixed pattern. */
#include "symbeam_radau.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct { double re, im; } cpx;

/* ------------------------------------------------------------------------------------------
 * Sparse LU without pivoting, of a pattern fixed at the start: the pivots are taken in the
 * order perm (states first, whose pivots are exactly c = gamma / h, then the algebraic
 * variables), the fill computed once by symbolic elimination; rows of L\U stored
 * compressed, columns sorted. */
typedef struct {
  int n, nnz;
  int *perm, *iperm;      /* pivot k is row and column perm[k] of A */
  int *rp, *ci, *dg;      /* row pointers, column indices, position of the diagonal */
} lu_t;

static void lu_free(lu_t* lu) {
  free(lu->perm); free(lu->iperm); free(lu->rp); free(lu->ci); free(lu->dg);
  memset(lu, 0, sizeof *lu);
}

/* The pattern of L\U for the entries (er[e], ec[e]) of A (the diagonal is added). */
static int lu_symbolic(lu_t* lu, int n, const int* perm, int nent, const int* er, const int* ec) {
  int i, k, e, p, q, cap = 4 * (nent + n) + 16, ok = 0;
  int *brp = calloc(n + 2, sizeof(int)), *bci = malloc((nent + 1) * sizeof(int));
  char* mark = calloc(n > 0 ? n : 1, 1);
  memset(lu, 0, sizeof *lu);
  lu->n = n;
  lu->perm = malloc((n + 1) * sizeof(int)); lu->iperm = malloc((n + 1) * sizeof(int));
  lu->rp = malloc((n + 1) * sizeof(int)); lu->dg = malloc((n + 1) * sizeof(int));
  lu->ci = malloc(cap * sizeof(int));
  if (!brp || !bci || !mark || !lu->perm || !lu->iperm || !lu->rp || !lu->dg || !lu->ci) goto done;
  for (k = 0; k < n; ++k) { lu->perm[k] = perm[k]; lu->iperm[perm[k]] = k; }
  for (e = 0; e < nent; ++e) brp[lu->iperm[er[e]] + 2]++;
  for (i = 0; i < n; ++i) brp[i + 2] += brp[i + 1];
  for (e = 0; e < nent; ++e) bci[brp[lu->iperm[er[e]] + 1]++] = lu->iperm[ec[e]];
  lu->rp[0] = 0;
  for (i = 0; i < n; ++i) {
    mark[i] = 1;
    for (p = brp[i]; p < brp[i + 1]; ++p) mark[bci[p]] = 1;
    for (k = 0; k < i; ++k)                  /* eliminating pivot k brings in row k of U */
      if (mark[k]) for (q = lu->dg[k] + 1; q < lu->rp[k + 1]; ++q) mark[lu->ci[q]] = 1;
    for (k = 0; k < n; ++k) {
      if (!mark[k]) continue;
      mark[k] = 0;
      if (lu->nnz >= cap) {
        int* grown = realloc(lu->ci, 2 * cap * sizeof(int));
        if (!grown) goto done;
        lu->ci = grown; cap *= 2;
      }
      if (k == i) lu->dg[i] = lu->nnz;
      lu->ci[lu->nnz++] = k;
    }
    lu->rp[i + 1] = lu->nnz;
  }
  ok = 1;
done:
  free(brp); free(bci); free(mark);
  if (!ok) lu_free(lu);
  return ok ? 0 : SB_ERR_MEMORY;
}

/* Position of entry (row, col) of A in the values of L\U, or -1 outside the pattern. */
static int lu_position(const lu_t* lu, int row, int col) {
  int i = lu->iperm[row], j = lu->iperm[col], lo = lu->rp[i], hi = lu->rp[i + 1] - 1;
  while (lo <= hi) {
    int mid = (lo + hi) / 2;
    if (lu->ci[mid] == j) return mid;
    if (lu->ci[mid] < j) lo = mid + 1; else hi = mid - 1;
  }
  return -1;
}

/* In-place factorisation of the values v (w: a zeroed work row of n), the diagonal of U
 * stored as its inverse; 1 on a zero or non-finite pivot. Then the solve of A y = b in place
 * (t: work of n). Real, and complex with the arithmetic written out (C99's complex product
 * checks every result for NaN, twice as slow here). */
static int lur_factor(const lu_t* lu, double* v, double* w) {
  int i, p, q;
  for (i = 0; i < lu->n; ++i) {
    for (p = lu->rp[i]; p < lu->rp[i + 1]; ++p) w[lu->ci[p]] = v[p];
    for (p = lu->rp[i]; p < lu->dg[i]; ++p) {
      int k = lu->ci[p];
      double l = w[k] * v[lu->dg[k]];
      w[k] = l;
      for (q = lu->dg[k] + 1; q < lu->rp[k + 1]; ++q) w[lu->ci[q]] -= l * v[q];
    }
    for (p = lu->rp[i]; p < lu->rp[i + 1]; ++p) { v[p] = w[lu->ci[p]]; w[lu->ci[p]] = 0; }
    if (!(fabs(v[lu->dg[i]]) > 0) || !isfinite(v[lu->dg[i]])) return 1;
    v[lu->dg[i]] = 1.0 / v[lu->dg[i]];
  }
  return 0;
}

static void lur_solve(const lu_t* lu, const double* v, double* b, double* t) {
  int i, p, n = lu->n;
  for (i = 0; i < n; ++i) t[i] = b[lu->perm[i]];
  for (i = 0; i < n; ++i) {
    double s = t[i];
    for (p = lu->rp[i]; p < lu->dg[i]; ++p) s -= v[p] * t[lu->ci[p]];
    t[i] = s;
  }
  for (i = n - 1; i >= 0; --i) {
    double s = t[i];
    for (p = lu->dg[i] + 1; p < lu->rp[i + 1]; ++p) s -= v[p] * t[lu->ci[p]];
    t[i] = s * v[lu->dg[i]];
  }
  for (i = 0; i < n; ++i) b[lu->perm[i]] = t[i];
}

static int luc_factor(const lu_t* lu, cpx* v, cpx* w) {
  int i, p, q;
  for (i = 0; i < lu->n; ++i) {
    double re, im, m;
    for (p = lu->rp[i]; p < lu->rp[i + 1]; ++p) w[lu->ci[p]] = v[p];
    for (p = lu->rp[i]; p < lu->dg[i]; ++p) {
      int k = lu->ci[p];
      cpx d = v[lu->dg[k]], l;
      l.re = w[k].re * d.re - w[k].im * d.im;
      l.im = w[k].re * d.im + w[k].im * d.re;
      w[k] = l;
      for (q = lu->dg[k] + 1; q < lu->rp[k + 1]; ++q) {
        cpx* o = &w[lu->ci[q]];
        o->re -= l.re * v[q].re - l.im * v[q].im;
        o->im -= l.re * v[q].im + l.im * v[q].re;
      }
    }
    for (p = lu->rp[i]; p < lu->rp[i + 1]; ++p) { v[p] = w[lu->ci[p]]; w[lu->ci[p]].re = w[lu->ci[p]].im = 0; }
    re = v[lu->dg[i]].re; im = v[lu->dg[i]].im; m = re * re + im * im;
    if (!(m > 0) || !isfinite(m)) return 1;
    v[lu->dg[i]].re = re / m; v[lu->dg[i]].im = -im / m;
  }
  return 0;
}

static void luc_solve(const lu_t* lu, const cpx* v, cpx* b, cpx* t) {
  int i, p, n = lu->n;
  for (i = 0; i < n; ++i) t[i] = b[lu->perm[i]];
  for (i = 0; i < n; ++i) {
    double sr = t[i].re, si = t[i].im;
    for (p = lu->rp[i]; p < lu->dg[i]; ++p) {
      const cpx a = v[p], x = t[lu->ci[p]];
      sr -= a.re * x.re - a.im * x.im;
      si -= a.re * x.im + a.im * x.re;
    }
    t[i].re = sr; t[i].im = si;
  }
  for (i = n - 1; i >= 0; --i) {
    double sr = t[i].re, si = t[i].im;
    cpx d = v[lu->dg[i]];
    for (p = lu->dg[i] + 1; p < lu->rp[i + 1]; ++p) {
      const cpx a = v[p], x = t[lu->ci[p]];
      sr -= a.re * x.re - a.im * x.im;
      si -= a.re * x.im + a.im * x.re;
    }
    t[i].re = sr * d.re - si * d.im;
    t[i].im = sr * d.im + si * d.re;
  }
  for (i = 0; i < n; ++i) b[lu->perm[i]] = t[i];
}

/* ------------------------------------------------------------------------------------------
 * The model's functions, called with casadi_real copies of double arguments. */
typedef struct {
  sb_eval_t f;
  const casadi_real** arg;
  casadi_real** res;
  casadi_int* iw;
  casadi_real* w;
  int n_arg, n_res;
} call_t;

static int call_init(call_t* c, sb_eval_t f, sb_work_t work) {
  casadi_int n_arg, n_res, n_iw, n_w;
  memset(c, 0, sizeof *c);
  if (!f || !work || work(&n_arg, &n_res, &n_iw, &n_w)) return SB_ERR_INPUT;
  c->f = f;
  c->n_arg = (int)n_arg;
  c->n_res = (int)n_res;
  c->arg = calloc(n_arg + 1, sizeof(casadi_real*));
  c->res = calloc(n_res + 1, sizeof(casadi_real*));
  c->iw = calloc(n_iw + 1, sizeof(casadi_int));
  c->w = calloc(n_w + 1, sizeof(casadi_real));
  return c->arg && c->res && c->iw && c->w ? SB_OK : SB_ERR_MEMORY;
}

static void call_free(call_t* c) { free(c->arg); free(c->res); free(c->iw); free(c->w); }

/* A Jacobian block: its pattern (entries row, col in the block) and values. */
typedef struct { int rows, cols, nnz, *r, *c, *pos; casadi_real* cv; double* v; } block_t;

static int block_init(block_t* b, const casadi_int* sp, int rows, int cols) {
  int j, k, dense;
  memset(b, 0, sizeof *b);
  if (!sp || sp[0] != rows || sp[1] != cols) return SB_ERR_INPUT;
  dense = cols > 0 && sp[2] == 1;               /* CasADi's abbreviation of a dense pattern */
  b->rows = rows; b->cols = cols;
  b->nnz = cols == 0 ? 0 : dense ? rows * cols : (int)sp[2 + cols];   /* no column: [rows, 0, 0 or 1] */
  b->r = malloc((b->nnz + 1) * sizeof(int)); b->c = malloc((b->nnz + 1) * sizeof(int));
  b->pos = malloc((b->nnz + 1) * sizeof(int));
  b->cv = malloc((b->nnz + 1) * sizeof(casadi_real)); b->v = malloc((b->nnz + 1) * sizeof(double));
  if (!b->r || !b->c || !b->pos || !b->cv || !b->v) return SB_ERR_MEMORY;
  for (j = 0; j < cols; ++j)
    for (k = dense ? j * rows : (int)sp[2 + j]; k < (dense ? (j + 1) * rows : (int)sp[3 + j]); ++k) {
      b->r[k] = dense ? k - j * rows : (int)sp[3 + cols + k];
      b->c[k] = j;
    }
  return SB_OK;
}

static void block_free(block_t* b) { free(b->r); free(b->c); free(b->pos); free(b->cv); free(b->v); }

/* ------------------------------------------------------------------------------------------ */
enum { B_ODE_X, B_ODE_Z, B_ALG_X, B_ALG_Z };
static const int BLOCK_OUT[4] = {1, 2, 6, 7};   /* jac_ode_x, jac_ode_z, jac_alg_x, jac_alg_z */

struct sb_radau {
  sb_model m;
  sb_options o;
  int nx, nz, n, n_test;
  call_t dae, jac, readout;
  casadi_real ct, *cx, *cz, *cp, *code, *calg;
  block_t blk[4];
  lu_t lu, luz;                     /* the Newton matrices; alg_z alone (the start) */
  int *xdiag, *zpos;
  double *e1, *ez, *wr;
  cpx *e2, *wc, *yc;
  double *atol, rtol, *p, *y, *y0f, *z1, *z2, *z3, *f1, *f2, *f3, *cont, *scal, *tmp, *ftmp;
  double t, t_end, t_out, h, hold, hacc, erracc, faccon, theta, thet, fnewt, hopt;
  int first, reject, last, caljac, need_jac, need_dec, nsing, started;
  sb_stats st;
};

/* Radau IIA, 3 stages: nodes, error weights, the eigenvalues of A^-1 (gamma, alpha +- i beta)
 * and the transformation T^-1 A^-1 T = [[gamma, 0, 0], [0, alpha, -beta], [0, beta, alpha]]. */
#define SQ6 2.449489742783178098197284
static const double C1 = (4.0 - SQ6) / 10.0, C2 = (4.0 + SQ6) / 10.0;
static const double DD1 = -(13.0 + 7.0 * SQ6) / 3.0, DD2 = (-13.0 + 7.0 * SQ6) / 3.0, DD3 = -1.0 / 3.0;
static const double U1 = 3.6378342527444957322, ALPH = 2.6810828736277521339, BETA = 3.0504301992474105694;
static const double T11 = 9.1232394870892942792e-02, T12 = -0.14125529502095420843, T13 = -3.0029194105147424492e-02,
                    T21 = 0.24171793270710701896, T22 = 0.20412935229379993199, T23 = 0.38294211275726193779,
                    T31 = 0.96604818261509293619;
static const double TI11 = 4.3255798900631553510, TI12 = 0.33919925181580986954, TI13 = 0.54177053993587487119,
                    TI21 = -4.1787185915519047273, TI22 = -0.32768282076106238708, TI23 = 0.47662355450055045196,
                    TI31 = -0.50287263494578687595, TI32 = 2.5719269498556054292, TI33 = -0.59603920482822492497;
#define UROUND 1e-16
#define NIT 7
#define SAFE 0.9
#define FACL 5.0
#define FACR 0.125
#define QUOT1 1.0
#define QUOT2 1.2

/* Chosen by measurement on symbeam's models (the paper's spin-ups, FEM 8 and NS-PIM 21, exact):
 * RADAU5's mapping of the tolerances to its order; a new Jacobian after a step whose Newton
 * iterations contracted by more than 0.1 (the Jacobian costs about nine evaluations of the
 * equations there; RADAU5's default is 0.001); the Newton iterations stopped at a tenth of
 * the error test (RADAU5: min(0.03, sqrt(rtol))). */
sb_options sb_default_options(double rtol, const double* atol) {
  sb_options o;
  memset(&o, 0, sizeof o);
  o.rtol = rtol;
  o.atol = atol;
  o.max_steps = 100000;
  o.radau5_tolerances = 1;
  o.jacobian_reuse = 0.1;
  o.newton_tolerance = 0.1;
  return o;
}

const char* sb_radau_message(int status) {
  switch (status) {
    case SB_OK: return "ok";
    case SB_ERR_MEMORY: return "out of memory";
    case SB_ERR_MODEL: return "the model's functions failed or gave values that are not finite";
    case SB_ERR_TOO_MUCH_WORK: return "too much work (the step limit was reached)";
    case SB_ERR_STEP_SMALL: return "the step size collapsed below the roundoff of t";
    case SB_ERR_SINGULAR: return "the Newton matrix stayed singular";
    case SB_ERR_INIT: return "no consistent algebraic variables at the start";
    case SB_ERR_INPUT: return "bad input (sizes, or an output time outside the integration)";
    default: return "unknown status";
  }
}

/* F(t, y) = (ode, alg) at y = (x, z) into f. */
static int eval_f(sb_radau* s, double t, const double* y, double* f) {
  int i;
  s->ct = (casadi_real)t;
  for (i = 0; i < s->nx; ++i) s->cx[i] = (casadi_real)y[i];
  for (i = 0; i < s->nz; ++i) s->cz[i] = (casadi_real)y[s->nx + i];
  s->dae.arg[0] = &s->ct; s->dae.arg[1] = s->cx; s->dae.arg[2] = s->cz; s->dae.arg[3] = s->cp;
  for (i = 0; i < s->dae.n_res; ++i) s->dae.res[i] = 0;
  s->dae.res[0] = s->code; s->dae.res[1] = s->calg;
  s->st.fevals++;
  if (s->dae.f(s->dae.arg, s->dae.res, s->dae.iw, s->dae.w, 0)) return SB_ERR_MODEL;
  for (i = 0; i < s->nx; ++i) f[i] = s->code[i];
  for (i = 0; i < s->nz; ++i) f[s->nx + i] = s->calg[i];
  for (i = 0; i < s->n; ++i) if (!isfinite(f[i])) return 1;          /* not finite: a smaller step */
  return SB_OK;
}

/* The Jacobian blocks at (t, y); f = F(t, y) (the nominal outputs jac_dae takes). */
static int eval_jac(sb_radau* s, double t, const double* y, const double* f) {
  int i, b, k;
  s->ct = (casadi_real)t;
  for (i = 0; i < s->nx; ++i) { s->cx[i] = (casadi_real)y[i]; s->code[i] = (casadi_real)f[i]; }
  for (i = 0; i < s->nz; ++i) { s->cz[i] = (casadi_real)y[s->nx + i]; s->calg[i] = (casadi_real)f[s->nx + i]; }
  memset(s->jac.arg, 0, 9 * sizeof(casadi_real*));
  s->jac.arg[0] = &s->ct; s->jac.arg[1] = s->cx; s->jac.arg[2] = s->cz; s->jac.arg[3] = s->cp;
  s->jac.arg[5] = s->code; s->jac.arg[6] = s->calg;
  for (i = 0; i < s->jac.n_res; ++i) s->jac.res[i] = 0;
  for (b = 0; b < 4; ++b) s->jac.res[BLOCK_OUT[b]] = s->blk[b].cv;
  s->st.jevals++;
  if (s->jac.f(s->jac.arg, s->jac.res, s->jac.iw, s->jac.w, 0)) return SB_ERR_MODEL;
  for (b = 0; b < 4; ++b)
    for (k = 0; k < s->blk[b].nnz; ++k) {
      s->blk[b].v[k] = s->blk[b].cv[k];
      if (!isfinite(s->blk[b].v[k])) return SB_ERR_MODEL;
    }
  return SB_OK;
}

/* E1 = fac1 M - J and E2 = (alphn + i betan) M - J, M = diag(I_nx, 0), factorised. */
static int decompose(sb_radau* s) {
  int b, k, i;
  double fac1 = U1 / s->h, alphn = ALPH / s->h, betan = BETA / s->h;
  memset(s->e1, 0, s->lu.nnz * sizeof(double));
  memset(s->e2, 0, s->lu.nnz * sizeof(cpx));
  for (b = 0; b < 4; ++b)
    for (k = 0; k < s->blk[b].nnz; ++k) { s->e1[s->blk[b].pos[k]] -= s->blk[b].v[k]; s->e2[s->blk[b].pos[k]].re -= s->blk[b].v[k]; }
  for (i = 0; i < s->nx; ++i) { s->e1[s->xdiag[i]] += fac1; s->e2[s->xdiag[i]].re += alphn; s->e2[s->xdiag[i]].im += betan; }
  s->st.factorisations++;
  return lur_factor(&s->lu, s->e1, s->wr) || luc_factor(&s->lu, s->e2, s->wc);
}

static double norm(const sb_radau* s, const double* v, int count) {
  double sum = 0.0;
  int i;
  for (i = 0; i < count; ++i) sum += (v[i] / s->scal[i]) * (v[i] / s->scal[i]);
  return sqrt(sum / (count > 0 ? count : 1));
}

static void set_scale(sb_radau* s) {
  int i;
  for (i = 0; i < s->n; ++i) s->scal[i] = s->atol[i] + s->rtol * fabs(s->y[i]);
}

sb_radau* sb_radau_new(const sb_model* model, const sb_options* options) {
  sb_radau* s = calloc(1, sizeof *s);
  int b, i, k, n, nent = 0, *er = 0, *ec = 0, *perm = 0, ok = 0;
  const int rows[4] = {0, 0, 1, 1}, cols[4] = {0, 1, 0, 1};
  if (!s) return 0;
  s->m = *model;
  s->o = *options;
  s->nx = model->nx; s->nz = model->nz; n = s->n = model->nx + model->nz;
  s->n_test = options->algebraic_error ? n : s->nx;
  if (call_init(&s->dae, model->dae, model->dae_work) || call_init(&s->jac, model->jac, model->jac_work)) goto done;
  if (model->readout && call_init(&s->readout, model->readout, model->readout_work)) goto done;
  if (s->jac.n_res < 8 || s->jac.n_arg < 9 || s->dae.n_arg < 4 || s->dae.n_res < 2 || !model->jac_sparsity_out) goto done;
  for (b = 0; b < 4; ++b) {
    int nr = rows[b] ? s->nz : s->nx, nc = cols[b] ? s->nz : s->nx;
    if (block_init(&s->blk[b], model->jac_sparsity_out(BLOCK_OUT[b]), nr, nc)) goto done;
    nent += s->blk[b].nnz;
  }
#define ALLOC(p, count) if (!((p) = calloc((count) + 1, sizeof *(p)))) goto done
  ALLOC(s->cx, s->nx); ALLOC(s->cz, s->nz); ALLOC(s->cp, model->np); ALLOC(s->p, model->np);
  ALLOC(s->code, s->nx); ALLOC(s->calg, s->nz);
  ALLOC(s->atol, n); ALLOC(s->y, n); ALLOC(s->y0f, n); ALLOC(s->z1, n); ALLOC(s->z2, n); ALLOC(s->z3, n);
  ALLOC(s->f1, n); ALLOC(s->f2, n); ALLOC(s->f3, n); ALLOC(s->cont, 4 * n); ALLOC(s->scal, n);
  ALLOC(s->tmp, n); ALLOC(s->ftmp, n); ALLOC(s->wr, n); ALLOC(s->wc, n); ALLOC(s->yc, n); ALLOC(s->xdiag, s->nx);
  ALLOC(er, nent + n); ALLOC(ec, nent + n); ALLOC(perm, n);
  /* the Newton matrix: the Jacobian's entries and the states' diagonal; states first */
  for (b = 0, nent = 0; b < 4; ++b)
    for (k = 0; k < s->blk[b].nnz; ++k) {
      er[nent] = s->blk[b].r[k] + (rows[b] ? s->nx : 0);
      ec[nent++] = s->blk[b].c[k] + (cols[b] ? s->nx : 0);
    }
  for (i = 0; i < n; ++i) perm[i] = i;
  if (lu_symbolic(&s->lu, n, perm, nent, er, ec)) goto done;
  for (b = 0, nent = 0; b < 4; ++b)
    for (k = 0; k < s->blk[b].nnz; ++k, ++nent) s->blk[b].pos[k] = lu_position(&s->lu, er[nent], ec[nent]);
  for (i = 0; i < s->nx; ++i) s->xdiag[i] = lu_position(&s->lu, i, i);
  ALLOC(s->e1, s->lu.nnz); ALLOC(s->e2, s->lu.nnz);
  /* alg_z alone, for the algebraic variables at the start */
  for (k = 0; k < s->blk[B_ALG_Z].nnz; ++k) { er[k] = s->blk[B_ALG_Z].r[k]; ec[k] = s->blk[B_ALG_Z].c[k]; }
  if (lu_symbolic(&s->luz, s->nz, perm, s->blk[B_ALG_Z].nnz, er, ec)) goto done;
  ALLOC(s->zpos, s->blk[B_ALG_Z].nnz); ALLOC(s->ez, s->luz.nnz);
  for (k = 0; k < s->blk[B_ALG_Z].nnz; ++k) s->zpos[k] = lu_position(&s->luz, er[k], ec[k]);
#undef ALLOC
  s->rtol = options->rtol;
  for (i = 0; i < n; ++i) s->atol[i] = options->atol ? options->atol[i] : 1e-8;
  if (options->radau5_tolerances) {      /* Hairer's mapping of the tolerance to order 5 */
    double r = 0.1 * pow(s->rtol, 2.0 / 3.0);
    for (i = 0; i < n; ++i) s->atol[i] *= r / s->rtol;
    s->rtol = r;
  }
  s->thet = options->jacobian_reuse > 0 ? options->jacobian_reuse : 0.001;
  s->fnewt = options->newton_tolerance > 0 ? options->newton_tolerance : fmax(10 * UROUND / s->rtol, fmin(0.03, sqrt(s->rtol)));
  ok = 1;
done:
  free(er); free(ec); free(perm);
  if (!ok) { sb_radau_free(s); return 0; }
  return s;
}

void sb_radau_free(sb_radau* s) {
  int b;
  if (!s) return;
  call_free(&s->dae); call_free(&s->jac); call_free(&s->readout);
  for (b = 0; b < 4; ++b) block_free(&s->blk[b]);
  lu_free(&s->lu); lu_free(&s->luz);
  free(s->cx); free(s->cz); free(s->cp); free(s->p); free(s->code); free(s->calg); free(s->atol); free(s->y);
  free(s->y0f); free(s->z1); free(s->z2); free(s->z3); free(s->f1); free(s->f2); free(s->f3); free(s->cont);
  free(s->scal); free(s->tmp); free(s->ftmp); free(s->wr); free(s->wc); free(s->yc); free(s->xdiag);
  free(s->e1); free(s->e2); free(s->zpos); free(s->ez);
  free(s);
}

/* alg(t, x, z) = 0 for z by Newton's method on alg_z, from the z in y. */
static int consistent_start(sb_radau* s) {
  int it, k, i, status;
  double size;
  for (it = 0; it < 20; ++it) {
    if ((status = eval_f(s, s->t, s->y, s->y0f))) return status > 0 ? SB_ERR_INIT : status;
    if ((status = eval_jac(s, s->t, s->y, s->y0f))) return status;
    memset(s->ez, 0, s->luz.nnz * sizeof(double));
    for (k = 0; k < s->blk[B_ALG_Z].nnz; ++k) s->ez[s->zpos[k]] += s->blk[B_ALG_Z].v[k];
    if (lur_factor(&s->luz, s->ez, s->wr)) return SB_ERR_INIT;
    for (i = 0; i < s->nz; ++i) s->tmp[i] = -s->y0f[s->nx + i];
    lur_solve(&s->luz, s->ez, s->tmp, s->ftmp);
    for (i = 0, size = 0; i < s->nz; ++i) {
      s->y[s->nx + i] += s->tmp[i];
      size = fmax(size, fabs(s->tmp[i]) / (s->atol[s->nx + i] + s->rtol * fabs(s->y[s->nx + i])));
    }
    if (size < 1e-6) return eval_f(s, s->t, s->y, s->y0f) ? SB_ERR_INIT : SB_OK;
  }
  return SB_ERR_INIT;
}

int sb_radau_init(sb_radau* s, double t0, double t_end, const double* x0, const double* z0, const double* p) {
  int i, status;
  if (!s || !(t_end >= t0)) return SB_ERR_INPUT;
  for (i = 0; i < s->m.np; ++i) { s->p[i] = p[i]; s->cp[i] = (casadi_real)p[i]; }
  for (i = 0; i < s->nx; ++i) s->y[i] = x0[i];
  for (i = 0; i < s->nz; ++i) s->y[s->nx + i] = z0 ? z0[i] : 0.0;
  memset(&s->st, 0, sizeof s->st);
  s->st.size = s->n;
  s->st.factor_nnz = s->lu.nnz;
  for (i = 0; i < 4; ++i) s->st.matrix_nnz += s->blk[i].nnz;
  s->t = s->t_out = t0; s->t_end = t_end;
  if (!z0 && s->nz) {
    if ((status = consistent_start(s))) return status;
  } else if ((status = eval_f(s, t0, s->y, s->y0f))) {
    return status > 0 ? SB_ERR_MODEL : status;
  }
  set_scale(s);
  for (i = 0; i < s->n; ++i) s->cont[i] = s->y[i];
  s->h = s->o.h0 > 10 * UROUND ? s->o.h0 : 1e-6;
  if (s->o.hmax > 0) s->h = fmin(s->h, s->o.hmax);
  s->last = 0;
  if (t0 + s->h * 1.0001 >= t_end) { s->h = t_end - t0; s->last = 1; }
  s->hold = s->h; s->hopt = s->h; s->faccon = 1.0; s->theta = s->thet; s->hacc = s->h; s->erracc = 1e-2;
  s->first = 1; s->reject = 0; s->caljac = 0; s->need_jac = 1; s->need_dec = 1; s->nsing = 0;
  s->started = 1;
  return SB_OK;
}

/* The error estimate of RADAU5 (Hairer & Wanner IV.8, (8.20) with (8.19) at rejections). */
static int error_estimate(sb_radau* s, double* err) {
  int i, n = s->n, status;
  double hee1 = DD1 / s->h, hee2 = DD2 / s->h, hee3 = DD3 / s->h;
  for (i = 0; i < n; ++i) {
    double f = hee1 * s->z1[i] + hee2 * s->z2[i] + hee3 * s->z3[i];
    s->ftmp[i] = i < s->nx ? f : 0.0;                         /* M f */
    s->tmp[i] = s->ftmp[i] + s->y0f[i];
  }
  lur_solve(&s->lu, s->e1, s->tmp, s->wr);
  s->st.solves++;
  *err = fmax(norm(s, s->tmp, s->n_test), 1e-10);
  if (*err < 1.0 || !(s->first || s->reject)) return SB_OK;
  for (i = 0; i < n; ++i) s->tmp[i] += s->y[i];
  if ((status = eval_f(s, s->t, s->tmp, s->tmp))) return status;
  for (i = 0; i < n; ++i) s->tmp[i] += s->ftmp[i];
  lur_solve(&s->lu, s->e1, s->tmp, s->wr);
  s->st.solves++;
  *err = fmax(norm(s, s->tmp, s->n_test), 1e-10);
  return SB_OK;
}

/* Shrink the step after a failed Newton iteration or a singular matrix (RADAU5's label 78). */
static void unexpected(sb_radau* s) {
  s->h *= 0.5;
  s->reject = 1; s->last = 0; s->need_dec = 1;
  if (!s->caljac) s->need_jac = 1;
}

/* One accepted step (with its rejected attempts). */
static int step(sb_radau* s) {
  int i, n = s->n, status, newt, bad_values = 0;
  double err, dyno, dynold = 1.0, thq, thqold = 1.0, hnew, quot, fac;
  for (;;) {
    if (s->need_jac) {
      if ((status = eval_jac(s, s->t, s->y, s->y0f))) return status;
      s->caljac = 1; s->need_jac = 0; s->need_dec = 1;
    }
    if (s->need_dec) {
      if (decompose(s)) {
        if (++s->nsing >= 5) return SB_ERR_SINGULAR;
        unexpected(s);
        continue;
      }
      s->need_dec = 0;
    }
    s->st.steps++;
    if (0.1 * fabs(s->h) <= fabs(s->t) * UROUND) return SB_ERR_STEP_SMALL;
    /* starting values: the last step's collocation polynomial, extrapolated */
    if (s->first || s->o.zero_start) {
      memset(s->z1, 0, n * sizeof(double)); memset(s->z2, 0, n * sizeof(double)); memset(s->z3, 0, n * sizeof(double));
      memset(s->f1, 0, n * sizeof(double)); memset(s->f2, 0, n * sizeof(double)); memset(s->f3, 0, n * sizeof(double));
    } else {
      double c3q = s->h / s->hold, c1q = C1 * c3q, c2q = C2 * c3q;
      for (i = 0; i < n; ++i) {
        double ak1 = s->cont[n + i], ak2 = s->cont[2 * n + i], ak3 = s->cont[3 * n + i];
        double z1i = c1q * (ak1 + (c1q - C2 + 1) * (ak2 + (c1q - C1 + 1) * ak3));
        double z2i = c2q * (ak1 + (c2q - C2 + 1) * (ak2 + (c2q - C1 + 1) * ak3));
        double z3i = c3q * (ak1 + (c3q - C2 + 1) * (ak2 + (c3q - C1 + 1) * ak3));
        s->z1[i] = z1i; s->z2[i] = z2i; s->z3[i] = z3i;
        s->f1[i] = TI11 * z1i + TI12 * z2i + TI13 * z3i;
        s->f2[i] = TI21 * z1i + TI22 * z2i + TI23 * z3i;
        s->f3[i] = TI31 * z1i + TI32 * z2i + TI33 * z3i;
      }
    }
    /* simplified Newton iterations on the transformed stage system */
    newt = 0;
    s->faccon = pow(fmax(s->faccon, UROUND), 0.8);
    s->theta = fabs(s->thet);
    for (;;) {
      double fac1 = U1 / s->h, alphn = ALPH / s->h, betan = BETA / s->h;
      if (newt >= NIT) break;
      for (i = 0; i < n; ++i) s->tmp[i] = s->y[i] + s->z1[i];
      if ((status = eval_f(s, s->t + C1 * s->h, s->tmp, s->z1)) < 0) return status;
      if (!status) {
        for (i = 0; i < n; ++i) s->tmp[i] = s->y[i] + s->z2[i];
        if ((status = eval_f(s, s->t + C2 * s->h, s->tmp, s->z2)) < 0) return status;
      }
      if (!status) {
        for (i = 0; i < n; ++i) s->tmp[i] = s->y[i] + s->z3[i];
        if ((status = eval_f(s, s->t + s->h, s->tmp, s->z3)) < 0) return status;
      }
      if (status) { newt = NIT; break; }                        /* not finite: a smaller step */
      for (i = 0; i < n; ++i) {
        double a1 = s->z1[i], a2 = s->z2[i], a3 = s->z3[i];
        s->z1[i] = TI11 * a1 + TI12 * a2 + TI13 * a3;
        s->z2[i] = TI21 * a1 + TI22 * a2 + TI23 * a3;
        s->z3[i] = TI31 * a1 + TI32 * a2 + TI33 * a3;
      }
      for (i = 0; i < s->nx; ++i) {                            /* - (T^-1 A^-1 T / h) M W */
        s->z1[i] -= fac1 * s->f1[i];
        s->z2[i] += -alphn * s->f2[i] + betan * s->f3[i];
        s->z3[i] += -alphn * s->f3[i] - betan * s->f2[i];
      }
      lur_solve(&s->lu, s->e1, s->z1, s->wr);
      for (i = 0; i < n; ++i) { s->yc[i].re = s->z2[i]; s->yc[i].im = s->z3[i]; }
      luc_solve(&s->lu, s->e2, s->yc, s->wc);
      for (i = 0; i < n; ++i) { s->z2[i] = s->yc[i].re; s->z3[i] = s->yc[i].im; }
      s->st.solves++; s->st.newton++;
      newt++;
      {
        double sum = 0.0;
        /* the states' increments: the algebraic variables follow them (index 1), and the
         * accelerations of the stiff axial modes carry the roundoff of their forces */
        for (i = 0; i < s->nx; ++i) {
          double d = 1.0 / s->scal[i];
          sum += (s->z1[i] * d) * (s->z1[i] * d) + (s->z2[i] * d) * (s->z2[i] * d) + (s->z3[i] * d) * (s->z3[i] * d);
        }
        dyno = sqrt(sum / (3.0 * s->nx));
      }
      if (newt > 1 && newt < NIT) {
        thq = dyno / dynold;
        s->theta = newt == 2 ? thq : sqrt(thq * thqold);
        thqold = thq;
        if (s->theta < 0.99) {
          double dyth;
          s->faccon = s->theta / (1.0 - s->theta);
          dyth = s->faccon * dyno * pow(s->theta, NIT - 1 - newt) / s->fnewt;
          if (dyth >= 1.0) {                                   /* too slow: a smaller step */
            double qnewt = fmax(1e-4, fmin(20.0, dyth));
            s->h *= 0.8 * pow(qnewt, -1.0 / (4.0 + NIT - 1 - newt));
            s->reject = 1; s->last = 0; s->need_dec = 1;
            if (!s->caljac) s->need_jac = 1;
            newt = -1;
            s->st.slow++;
            break;
          }
        } else {
          newt = NIT;                                          /* diverging */
          break;
        }
      }
      dynold = fmax(dyno, UROUND);
      for (i = 0; i < n; ++i) {
        double f1i = s->f1[i] + s->z1[i], f2i = s->f2[i] + s->z2[i], f3i = s->f3[i] + s->z3[i];
        s->f1[i] = f1i; s->f2[i] = f2i; s->f3[i] = f3i;
        s->z1[i] = T11 * f1i + T12 * f2i + T13 * f3i;
        s->z2[i] = T21 * f1i + T22 * f2i + T23 * f3i;
        s->z3[i] = T31 * f1i + f2i;
      }
      if (s->faccon * dyno <= s->fnewt) break;
    }
    if (newt < 0) continue;                                    /* retry with the smaller step */
    if (newt >= NIT) {
      s->st.diverged++;
      if (++bad_values > 60) return SB_ERR_STEP_SMALL;
      unexpected(s);
      continue;
    }
    if ((status = error_estimate(s, &err)) < 0) return status;
    if (status) err = 1e10;
    fac = fmin(SAFE, SAFE * (1 + 2 * NIT) / (newt + 2 * NIT));
    quot = fmax(FACR, fmin(FACL, pow(err, 0.25) / fac));
    hnew = s->h / quot;
    if (err < 1.0) {                                           /* accepted */
      s->first = 0;
      s->st.accepted++;
      if (s->st.accepted > 1) {                                /* Gustafsson's predictive controller */
        double facgus = (s->hacc / s->h) * pow(err * err / s->erracc, 0.25) / SAFE;
        facgus = fmax(FACR, fmin(FACL, facgus));
        quot = fmax(quot, facgus);
        hnew = s->h / quot;
      }
      s->hacc = s->h;
      s->erracc = fmax(1e-2, err);
      s->hold = s->h;
      s->t = s->last ? s->t_end : s->t + s->h;
      for (i = 0; i < n; ++i) {
        double z1i = s->z1[i], z2i = s->z2[i], z3i = s->z3[i], ak, acont3;
        s->y[i] += z3i;
        s->cont[n + i] = (z2i - z3i) / (C2 - 1);
        ak = (z1i - z2i) / (C1 - C2);
        acont3 = z1i / C1;
        acont3 = (ak - acont3) / C2;
        s->cont[2 * n + i] = (ak - s->cont[n + i]) / (C1 - 1);
        s->cont[3 * n + i] = s->cont[2 * n + i] - acont3;
        s->cont[i] = s->y[i];
      }
      set_scale(s);
      s->caljac = 0;
      if ((status = eval_f(s, s->t, s->y, s->y0f))) return status < 0 ? status : SB_ERR_MODEL;
      if (s->last) { s->h = s->hopt; return SB_OK; }
      {
        double hmaxn = s->o.hmax > 0 ? fmin(s->o.hmax, s->t_end - s->t) : s->t_end - s->t, qt;
        hnew = fmin(hnew, hmaxn);
        s->hopt = fmin(s->h, hnew);
        if (s->reject) hnew = fmin(hnew, s->h);
        s->reject = 0;
        if (s->t + hnew / QUOT1 >= s->t_end) {
          s->h = s->t_end - s->t;
          s->last = 1;
        } else {
          qt = hnew / s->h;
          if (s->theta <= s->thet && qt >= QUOT1 && qt <= QUOT2) return SB_OK;   /* same h, same LU */
          s->h = hnew;
        }
      }
      s->need_dec = 1;
      if (s->theta > s->thet) s->need_jac = 1;
      return SB_OK;
    }
    /* rejected */
    s->reject = 1; s->last = 0;
    s->h = s->first ? 0.1 * s->h : hnew;
    if (s->st.accepted >= 1) s->st.rejected++;
    s->need_dec = 1;
    if (!s->caljac) s->need_jac = 1;
  }
}

int sb_radau_advance(sb_radau* s, double t_out, double* x, double* z) {
  long start;
  int i, status, n;
  if (!s) return SB_ERR_INPUT;
  start = s->st.steps;
  n = s->n;
  if ( !s->started || t_out < s->t_out || t_out > s->t_end + 1e-12 * fabs(s->t_end)) return SB_ERR_INPUT;
  t_out = fmin(t_out, s->t_end);
  while (s->t < t_out) {
    if (s->o.max_steps > 0 && s->st.steps - start >= s->o.max_steps) return SB_ERR_TOO_MUCH_WORK;
    if ((status = step(s))) return status;
  }
  s->t_out = t_out;
  if (t_out == s->t || s->st.accepted == 0) {
    for (i = 0; i < n; ++i) s->tmp[i] = s->y[i];
  } else {                          /* the collocation polynomial of the last step */
    double r = (t_out - s->t) / s->hold;
    for (i = 0; i < n; ++i)
      s->tmp[i] = s->cont[i] + r * (s->cont[n + i] + (r - C2 + 1) * (s->cont[2 * n + i] + (r - C1 + 1) * s->cont[3 * n + i]));
  }
  if (x) for (i = 0; i < s->nx; ++i) x[i] = s->tmp[i];
  if (z) for (i = 0; i < s->nz; ++i) z[i] = s->tmp[s->nx + i];
  return SB_OK;
}

int sb_radau_outputs(sb_radau* s, int n_out, const double* t_out, double* x_out, double* z_out, int* done) {
  int k, status = SB_OK;
  for (k = 0; k < n_out; ++k) {
    if ((status = sb_radau_advance(s, t_out[k], x_out ? x_out + (long)k * s->nx : 0, z_out ? z_out + (long)k * s->nz : 0)))
      break;
  }
  if (done) *done = k;
  return status;
}

double sb_radau_time(const sb_radau* s) { return s->t; }

int sb_radau_tip(sb_radau* s, double t, const double* x, const double* z, double* ux, double* uy, double* vy) {
  int i;
  casadi_real out[3];
  if (!s || !s->readout.f || s->readout.n_res < 6) return SB_ERR_INPUT;
  s->ct = (casadi_real)t;
  for (i = 0; i < s->nx; ++i) s->cx[i] = (casadi_real)x[i];
  for (i = 0; i < s->nz; ++i) s->cz[i] = (casadi_real)z[i];
  s->readout.arg[0] = &s->ct; s->readout.arg[1] = s->cx; s->readout.arg[2] = s->cz; s->readout.arg[3] = s->cp;
  for (i = 0; i < s->readout.n_res; ++i) s->readout.res[i] = 0;
  for (i = 0; i < 3; ++i) s->readout.res[3 + i] = out + i;
  if (s->readout.f(s->readout.arg, s->readout.res, s->readout.iw, s->readout.w, 0)) return SB_ERR_MODEL;
  if (ux) *ux = out[0];
  if (uy) *uy = out[1];
  if (vy) *vy = out[2];
  return SB_OK;
}
int sb_radau_output(sb_radau* s, double t, const double* x, const double* z, int k, double* value) {
  int i;
  casadi_real out;
  if (!s || !s->readout.f || k < 2 || k >= s->readout.n_res || !value) return SB_ERR_INPUT;
  s->ct = (casadi_real)t;
  for (i = 0; i < s->nx; ++i) s->cx[i] = (casadi_real)x[i];
  for (i = 0; i < s->nz; ++i) s->cz[i] = (casadi_real)z[i];
  s->readout.arg[0] = &s->ct; s->readout.arg[1] = s->cx; s->readout.arg[2] = s->cz; s->readout.arg[3] = s->cp;
  for (i = 0; i < s->readout.n_res; ++i) s->readout.res[i] = 0;
  s->readout.res[k] = &out;
  if (s->readout.f(s->readout.arg, s->readout.res, s->readout.iw, s->readout.w, 0)) return SB_ERR_MODEL;
  *value = out;
  return SB_OK;
}
const sb_stats* sb_radau_stats(const sb_radau* s) { return &s->st; }
long sb_eval_points(sb_eval_t f, sb_work_t work, long n, int n_in, const casadi_real* const* in, const long* in_step,
                    int n_out, casadi_real* const* out, const long* out_step) {
  call_t c;
  long k, failed = 0;
  int i;
  if (call_init(&c, f, work) || n_in > c.n_arg || n_out > c.n_res) { call_free(&c); return -1; }
  for (k = 0; k < n && !failed; ++k) {
    for (i = 0; i < c.n_arg; ++i) c.arg[i] = i < n_in && in[i] ? in[i] + k * in_step[i] : 0;
    for (i = 0; i < c.n_res; ++i) c.res[i] = i < n_out && out[i] ? out[i] + k * out_step[i] : 0;
    if (c.f(c.arg, c.res, c.iw, c.w, 0)) failed = k + 1;
  }
  call_free(&c);
  return failed;
}

