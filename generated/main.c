/* Standalone use of the generated C: the 21-node NS-PIM spin-up (Omega0 = 4 rad/s, Ts = 15 s)
 * integrated in plain C by symbeam's Radau IIA integrator (symbeam_radau.h: three stages,
 * order 5, L-stable, variable step with error control, sparse LU of the Newton matrix),
 * printing the tip deflection every 0.1 s:
 *
 *     ./spinup T_END [name=value ...]
 *
 * prints "t tip_uy tip_ux" (s, m, m) at t = 0, 0.1, ..., T_END, and on stderr the run's time
 * and the integrator's work. The parameters (beam, hub, drive: p[] in MODEL.h) default to
 * SYMBEAM_P_DEFAULTS, the values the sources were generated with, and the tolerances to the
 * library's defaults (SYMBEAM_RTOL, SYMBEAM_ATOL); name=value arguments override them:
 *     ./spinup 20 omega0=6 E=50e9          (one library for every value)
 *     ./spinup 20 rtol=1e-8 atol=1e-10     (atol scales every absolute tolerance by atol / 1e-8)
 * Exit status 0 done, 1 the integration failed (what was printed stands), 2 bad input.
 *
 * Build: make             (cc and libm; `make spinup_float` for float model functions)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include MODEL_HEADER

#define NX SYMBEAM_NX
#define NZ SYMBEAM_NZ

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char** argv) {
  static const char* names[SYMBEAM_NP] = SYMBEAM_P_NAMES;
  double p[SYMBEAM_NP] = SYMBEAM_P_DEFAULTS, atol[NX + NZ] = SYMBEAM_ATOL;
  double rtol = SYMBEAM_RTOL, atol_scale = 1.0, x[NX], z[NZ + 1], ux, uy, t_end, started;
  sb_model model = SYMBEAM_MODEL;
  sb_options options;
  sb_radau* s;
  const sb_stats* st;
  int a, i, k, n, status;
  char* end;
  if (argc < 2 || !((t_end = strtod(argv[1], &end)) >= 0) || *end) {
    fprintf(stderr, "usage: %s T_END [name=value ...] (T_END >= 0 in s; names: rtol, atol and p[] of %s)\n",
            argv[0], MODEL_HEADER);
    return 2;
  }
  for (a = 2; a < argc; ++a) {                       /* name=value */
    const char* eq = strchr(argv[a], '=');
    size_t len = eq ? (size_t)(eq - argv[a]) : 0;
    double value = eq ? strtod(eq + 1, &end) : 0.0;
    if (!eq || *end || eq[1] == 0) { fprintf(stderr, "bad argument %s (name=value)\n", argv[a]); return 2; }
    if (len == 4 && !strncmp(argv[a], "rtol", 4)) { rtol = value; continue; }
    if (len == 4 && !strncmp(argv[a], "atol", 4)) { atol_scale = value / 1e-8; continue; }
    for (k = 0; k < SYMBEAM_NP && (strncmp(argv[a], names[k], len) || names[k][len]); ++k) {}
    if (k == SYMBEAM_NP) { fprintf(stderr, "unknown parameter %s (see %s)\n", argv[a], MODEL_HEADER); return 2; }
    p[k] = value;
  }
  if (!(rtol > 0 && rtol < 1 && atol_scale > 0)) { fprintf(stderr, "bad tolerances rtol=%g atol=%g\n", rtol, 1e-8 * atol_scale); return 2; }
  for (i = 0; i < NX + NZ; ++i) atol[i] *= atol_scale;
  options = sb_default_options(rtol, atol);
  if (!(s = sb_radau_new(&model, &options))) { fprintf(stderr, "cannot set up the integrator\n"); return 1; }
  memset(x, 0, sizeof x);                            /* at rest, hub angle 0; z solved at the start */
  started = now();
  if ((status = sb_radau_init(s, 0.0, t_end, x, NULL, p))) {
    fprintf(stderr, "start: %s\n", sb_radau_message(status));
    return 1;
  }
  printf("# t  tip_uy  tip_ux  (m)\n");
  n = (int)(t_end / 0.1 + 1e-9);
  for (k = 0; k <= n; ++k) {
    double t = k == n && t_end - 0.1 * k < 1e-9 ? t_end : 0.1 * k;
    if (k > 0 && (status = sb_radau_advance(s, t, x, z))) {
      fprintf(stderr, "failed after t = %.4f s: %s\n", sb_radau_time(s), sb_radau_message(status));
      return 1;
    }
    if (k == 0) sb_radau_advance(s, 0.0, x, z);
    sb_radau_tip(s, t, x, z, &ux, &uy, NULL);
    printf("%.4f %.12e %.12e\n", t, uy, ux);
  }
  st = sb_radau_stats(s);
  fprintf(stderr, "# %g s of spin-up in %.4f s: %ld steps (%ld rejected), %ld evaluations of the equations, "
          "%ld of their Jacobian, %ld factorisations\n", t_end, now() - started, st->accepted, st->rejected,
          st->fevals, st->jevals, st->factorisations);
  sb_radau_free(s);
  return 0;
}
