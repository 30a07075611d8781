/* Standalone use of the generated C: the 21-node NS-PIM spin-up (Omega0 = 4 rad/s, Ts = 15 s)
 * integrated in plain C by symbeam's Radau IIA integrator (symbeam_radau.h: three stages,
 * order 5, L-stable, variable step with error control, sparse LU of the Newton matrix),
 * printing the tip deflection every 0.1 s:
 *
 *     ./spinup T_END [name=value ...]
 *
 * prints "t tip_uy tip_ux" (s, m, m; a 3-D model's "t tip_uy tip_ux tip_uz") at t = 0, 0.1, ...,
 * T_END, and on stderr the run's time and the integrator's work. The parameters (beam, hub, drive: p[] in MODEL.h) default to
 * SYMBEAM_P_DEFAULTS, the values the sources were generated with, and the tolerances to the
 * library's defaults (SYMBEAM_RTOL, SYMBEAM_ATOL); name=value arguments override them:
 *     ./spinup 20 omega0=6 E=50e9          (one library for every value)
 *     ./spinup 20 rtol=1e-8 atol=1e-10     (atol scales every absolute tolerance by atol / 1e-8)
 * Exit status 0 done, 1 the integration failed (what was printed stands), 2 bad input: one line on
 * stderr naming the argument, its value and what is allowed, symbeam's own rule for it (T_END
 * finite, > 0 and at most MAX_OUTPUT_TIMES output steps; each parameter finite, |value| <= 1e30
 * and, as Beam and the drives require, E, rho, S, I >= 1e-30, ts, tt > 0, J_h, a, omega0, ...
 * >= 0; rtol in (0, 1e-2], atol in (1e-16, 1e-2] m), before anything is printed.
 *
 * Build: make             (cc and libm; `make spinup_float` for float model functions)
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include MODEL_HEADER

#define NX SYMBEAM_NX
#define NZ SYMBEAM_NZ

#define DT 0.1                     /* the output step (s) */
#define MAGNITUDE 1e30             /* symbeam.errors.MAGNITUDE: the largest |value| of a physical input */
#define MAX_OUTPUT_TIMES 2000000   /* symbeam.limits.MAX_OUTPUT_TIMES: the most output steps, T_END / DT */
#define RTOL_MAX 1e-2              /* symbeam.simulation.checks.RTOL_MAX, and ATOL_MIN, ATOL_MAX of 1 m */
#define ATOL_MIN 1e-16
#define ATOL_MAX 1e-2

/* What a parameter may be besides finite and |value| <= MAGNITUDE (symbeam/beam.py, symbeam/drive.py):
 * at least `low`, or more than `low` if `strict`; one not listed (t_shift, tau0, d_t, g_angle) may
 * be any such number. An indexed name ("E[2]": a beam of several) follows its base ("E"). */
static const struct { const char* name; double low; int strict; } rules[] = {
  {"E", 1 / MAGNITUDE, 0}, {"rho", 1 / MAGNITUDE, 0}, {"S", 1 / MAGNITUDE, 0}, {"I", 1 / MAGNITUDE, 0},
  {"ts", 0, 1}, {"tt", 0, 1}, {"omega0", 0, 0}, {"J_h", 0, 0}, {"a", 0, 0}, {"m_t", 0, 0}, {"J_t", 0, 0},
  {"d_eps", 0, 0}, {"d_K", 0, 0}, {"g", 0, 0}};

static const char* prog;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* Whether `text` is a whole number (strtod's syntax, nothing after it), in *x. */
static int number(const char* text, double* x) {
  char* end;
  *x = strtod(text, &end);
  return end != text && !*end;
}

/* Refuse the argument `arg`, `name` the text before it (exit status 2): what is allowed, printf-style. */
static int refuse(const char* name, const char* arg, const char* allowed, ...) {
  va_list ap;
  fprintf(stderr, "%s: %s%s is not allowed: ", prog, name, arg);
  va_start(ap, allowed);
  vfprintf(stderr, allowed, ap);
  va_end(ap);
  fputc('\n', stderr);
  return 2;
}

/* 0 if the parameter `name` (its first `len` characters) may be x, else refuse(arg). */
static int check_parameter(const char* arg, const char* name, int len, double x) {
  int base = (int)strcspn(name, "["), r;
  base = base < len ? base : len;
  for (r = 0; r < (int)(sizeof rules / sizeof rules[0]); ++r)
    if (!strncmp(name, rules[r].name, base) && !rules[r].name[base]) {
      double low = rules[r].low;
      if (isfinite(x) && fabs(x) <= MAGNITUDE && (rules[r].strict ? x > low : x >= low)) return 0;
      return refuse("", arg, "a finite number, %g %s %.*s <= %g", low, rules[r].strict ? "<" : "<=", len, name,
                    MAGNITUDE);
    }
  return isfinite(x) && fabs(x) <= MAGNITUDE ? 0 : refuse("", arg, "a finite number, |%.*s| <= %g", len, name, MAGNITUDE);
}

static int usage(void) {
  fprintf(stderr, "usage: %s T_END [name=value ...]: t tip_uy tip_ux every %g s to T_END (s, > 0, at most %d "
          "steps); names: rtol, atol and p[] of %s; exit status 0 done, 1 the integration failed, 2 bad input\n",
          prog, DT, MAX_OUTPUT_TIMES, MODEL_HEADER);
  return 2;
}

int main(int argc, char** argv) {
  static const char* names[SYMBEAM_NP] = SYMBEAM_P_NAMES;
  double p[SYMBEAM_NP] = SYMBEAM_P_DEFAULTS, atol[NX + NZ] = SYMBEAM_ATOL;
  double rtol = SYMBEAM_RTOL, atol_scale = 1.0, x[NX], z[NZ + 1], ux, uy, uz = 0.0, t_end, started, value;
  sb_model model = SYMBEAM_MODEL;
  sb_options options;
  sb_radau* s;
  const sb_stats* st;
  int a, i, k, n, status;
  prog = strrchr(argv[0], '/') ? strrchr(argv[0], '/') + 1 : argv[0];
  if (argc < 2) return usage();
  if (!number(argv[1], &t_end) || !(t_end > 0 && isfinite(t_end)))
    return refuse("T_END=", argv[1], "a finite number of seconds > 0 (at most %g s: %d output steps of %g s)",
                  MAX_OUTPUT_TIMES * DT, MAX_OUTPUT_TIMES, DT);
  if (t_end / DT > MAX_OUTPUT_TIMES)
    return refuse("T_END=", argv[1], "at most %d output steps of %g s (T_END <= %g s; %.3g asked for)",
                  MAX_OUTPUT_TIMES, DT, MAX_OUTPUT_TIMES * DT, t_end / DT);
  for (a = 2; a < argc; ++a) {                       /* name=value */
    const char* eq = strchr(argv[a], '=');
    int len = eq ? (int)(eq - argv[a]) : 0;
    if (!len || !number(eq + 1, &value)) {
      fprintf(stderr, "%s: bad argument '%s': NAME=VALUE with VALUE a number\n", prog, argv[a]);
      return 2;
    }
    if (len == 4 && !strncmp(argv[a], "rtol", 4)) {
      if (!(value > 0 && value <= RTOL_MAX)) return refuse("", argv[a], "a number in (0, %g]", RTOL_MAX);
      rtol = value;
      continue;
    }
    if (len == 4 && !strncmp(argv[a], "atol", 4)) {
      if (!(value > ATOL_MIN && value <= ATOL_MAX))
        return refuse("", argv[a], "a number in (%g, %g] (m of displacement)", ATOL_MIN, ATOL_MAX);
      atol_scale = value / 1e-8;
      continue;
    }
    for (k = 0; k < SYMBEAM_NP && (strncmp(argv[a], names[k], len) || names[k][len]); ++k) {}
    if (k == SYMBEAM_NP) {
      fprintf(stderr, "%s: unknown parameter '%.*s' in %s: the names are rtol, atol", prog, len, argv[a], argv[a]);
      for (k = 0; k < SYMBEAM_NP; ++k) fprintf(stderr, ", %s", names[k]);
      fprintf(stderr, " (p[] of %s)\n", MODEL_HEADER);
      return 2;
    }
    if ((status = check_parameter(argv[a], names[k], len, value))) return status;
    p[k] = value;
  }
  for (i = 0; i < NX + NZ; ++i) atol[i] *= atol_scale;
  options = sb_default_options(rtol, atol);
  if (!(s = sb_radau_new(&model, &options))) { fprintf(stderr, "cannot set up the integrator\n"); return 1; }
  memset(x, 0, sizeof x);                            /* at rest, hub angle 0; z solved at the start */
  started = now();
  if ((status = sb_radau_init(s, 0.0, t_end, x, NULL, p))) {
    fprintf(stderr, "start: %s\n", sb_radau_message(status));
    return 1;
  }
#ifdef SYMBEAM_CHANNEL_TIP_UZ
  printf("# t  tip_uy  tip_ux  tip_uz  (m)\n");         /* a 3-D model: the flapwise tip as well */
#else
  printf("# t  tip_uy  tip_ux  (m)\n");
#endif
  n = (int)(t_end / DT + 1e-9);
  for (k = 0; k <= n; ++k) {
    double t = k == n && t_end - DT * k < 1e-9 ? t_end : DT * k;
    if (k > 0 && (status = sb_radau_advance(s, t, x, z))) {
      fprintf(stderr, "failed after t = %.4f s: %s\n", sb_radau_time(s), sb_radau_message(status));
      return 1;
    }
    if (k == 0) sb_radau_advance(s, 0.0, x, z);
    sb_radau_tip(s, t, x, z, &ux, &uy, NULL);
#ifdef SYMBEAM_CHANNEL_TIP_UZ
    sb_radau_output(s, t, x, z, SYMBEAM_CHANNEL_TIP_UZ, &uz);
    printf("%.4f %.12e %.12e %.12e\n", t, uy, ux, uz);
#else
    printf("%.4f %.12e %.12e\n", t, uy, ux);
#endif
  }
  st = sb_radau_stats(s);
  fprintf(stderr, "# %g s of spin-up in %.4f s: %ld steps (%ld rejected), %ld evaluations of the equations, "
          "%ld of their Jacobian, %ld factorisations\n", t_end, now() - started, st->accepted, st->rejected,
          st->fevals, st->jevals, st->factorisations);
  sb_radau_free(s);
  return 0;
}
