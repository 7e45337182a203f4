/* MuJoCo's stepping loop in C, no Python per step: replays a recorded control trace.

   mujoco_c_loop MODEL.xml TRACE.bin INTEGRATOR REPEATS

   TRACE.bin (float64, little-endian): nstep, nu, na, then the initial activations (na values),
   then nstep rows of nu controls, one row per mj_step. INTEGRATOR: euler | rk4. Prints the best
   wall time of REPEATS replays (each from mj_resetData and the initial activations) and the end
   state's first 10 qpos, so the caller can check that the replay is the recorded run.
   Built by scripts/anchors/c_loop.py against the libmujoco of the mujoco Python wheel. */
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s MODEL.xml TRACE.bin euler|rk4 REPEATS\n", argv[0]);
    return 2;
  }
  char err[1000] = "";
  mjModel *m = mj_loadXML(argv[1], NULL, err, sizeof err);
  if (!m) {
    fprintf(stderr, "%s: %s\n", argv[1], err);
    return 2;
  }
  if (strcmp(argv[3], "euler") == 0) {
    m->opt.integrator = mjINT_EULER;
  } else if (strcmp(argv[3], "rk4") == 0) {
    m->opt.integrator = mjINT_RK4;
  } else {
    fprintf(stderr, "integrator %s: expected euler or rk4\n", argv[3]);
    return 2;
  }
  FILE *f = fopen(argv[2], "rb");
  double hdr[3];
  if (!f || fread(hdr, sizeof(double), 3, f) != 3) {
    fprintf(stderr, "%s: cannot read the trace header\n", argv[2]);
    return 2;
  }
  long nstep = (long)hdr[0];
  int nu = (int)hdr[1], na = (int)hdr[2];
  if (nu != m->nu || na != m->na || nstep <= 0) {
    fprintf(stderr, "%s: nu %d, na %d (model: %d, %d), %ld steps\n", argv[2], nu, na, m->nu, m->na, nstep);
    return 2;
  }
  double *act0 = malloc(sizeof(double) * (na > 0 ? na : 1));
  double *ctrl = malloc(sizeof(double) * nstep * nu);
  if (fread(act0, sizeof(double), na, f) != (size_t)na ||
      fread(ctrl, sizeof(double), nstep * nu, f) != (size_t)(nstep * nu)) {
    fprintf(stderr, "%s: short trace\n", argv[2]);
    return 2;
  }
  fclose(f);
  mjData *d = mj_makeData(m);
  int repeats = atoi(argv[4]);
  double best = 1e300;
  for (int r = 0; r < repeats; r++) {
    mj_resetData(m, d);
    memcpy(d->act, act0, sizeof(double) * na);
    double t0 = now_s();
    for (long k = 0; k < nstep; k++) {
      memcpy(d->ctrl, ctrl + k * nu, sizeof(double) * nu);
      mj_step(m, d);
    }
    double w = now_s() - t0;
    if (w < best) best = w;
  }
  printf("wall_s %.6f steps %ld qpos", best, nstep);
  for (int i = 0; i < 10 && i < m->nq; i++) printf(" %.17g", d->qpos[i]);
  printf("\n");
  mj_deleteData(d);
  mj_deleteModel(m);
  free(act0);
  free(ctrl);
  return 0;
}
