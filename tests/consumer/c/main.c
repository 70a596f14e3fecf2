/* Steps a free-fall scene given as JSON text through drape's C API and checks the
 * positions it copies out against the closed form (velocity Verlet: exact for a
 * constant acceleration), then that bad input comes back as a status and a message. */
#include <drape/drape_c.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char* const kScene =
    "{ \"name\": \"c_consumer\", \"backend\": \"cpu\","
    "  \"time\": { \"dt\": 0.01, \"steps\": 100, \"integrator\": \"verlet\" },"
    "  \"gravity\": [0, -9.81, 0],"
    "  \"particles\": [ { \"positions\": [[0, 10, 0], [2, 0, 1]], \"velocities\": [[1, 2, 0], [0, 20, -1]],"
    "                     \"mass\": 1.0, \"radius\": 0.1 } ] }";

static int check(const char* what, double got, double want) {
  if (fabs(got - want) <= 1e-9) return 0;
  fprintf(stderr, "FAIL %s: got %.17g, want %.17g\n", what, got, want);
  return 1;
}

int main(void) {
  const double x0[2][3] = {{0, 10, 0}, {2, 0, 1}}, v0[2][3] = {{1, 2, 0}, {0, 20, -1}}, g = -9.81;
  double xyz[6];
  int failures = 0, k, c;
  drape_sim* sim = drape_create(kScene, NULL);
  if (!sim) {
    fprintf(stderr, "FAIL drape_create: %s\n", drape_last_error());
    return 1;
  }
  /* In two pieces; the second asks for more steps than are left and stops at the end. */
  if (drape_step(sim, 40) != 0 || drape_step(sim, 1000) != 0) {
    fprintf(stderr, "FAIL drape_step: %s\n", drape_last_error());
    return 1;
  }
  failures += check("time", drape_time(sim), 1.0);
  failures += !drape_done(sim);
  if (drape_particle_count(sim) != 2 || drape_copy_positions(sim, xyz, 6) != 0) {
    fprintf(stderr, "FAIL reading back: %s\n", drape_last_error());
    return 1;
  }
  for (k = 0; k < 2; ++k)
    for (c = 0; c < 3; ++c) {
      const double t = 1.0, a = c == 1 ? g : 0.0;
      failures += check("position", xyz[3 * k + c], x0[k][c] + v0[k][c] * t + 0.5 * a * t * t);
    }

  /* Errors: a status code and a message, never a crash. */
  failures += drape_copy_positions(sim, xyz, 5) != 2;       /* too small */
  failures += drape_step(sim, 1) != 2;                      /* already finished */
  failures += drape_create("{ \"time\": 3 }", NULL) != NULL; /* invalid scene */
  failures += strstr(drape_last_error(), "time") == NULL;   /* names the key */
  failures += drape_create(kScene, "abacus") != NULL;       /* unknown backend */
  drape_destroy(sim);
  drape_destroy(NULL);
  if (failures) {
    fprintf(stderr, "FAIL: %d check(s); last error: %s\n", failures, drape_last_error());
    return 1;
  }
  printf("drape C consumer: OK\n");
  return 0;
}
