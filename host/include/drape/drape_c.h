/* drape's C API: for programs in C and for other languages' foreign-function
 * interfaces. Create a simulation from scene JSON text or a scene file, step it, read
 * and write the particles by id, read the stats, destroy it.
 *
 *   drape_sim* sim = drape_create(json_text, NULL);
 *   if (!sim) { fprintf(stderr, "%s\n", drape_last_error()); return 2; }
 *   drape_step(sim, 100);
 *   ...
 *   drape_destroy(sim);
 *
 * Status codes are the `drape` command's exit codes: 0 ok, 1 failure (device, memory,
 * anything else), 2 bad input (invalid scene, bad argument), 3 the run became unstable.
 * No C++ exception ever crosses this interface. A failed call leaves its message in
 * drape_last_error() (per thread). A drape_sim is not safe to use from two threads at
 * once; distinct ones are independent. */
#ifndef DRAPE_DRAPE_C_H
#define DRAPE_DRAPE_C_H

#include <stdint.h>

#include "drape/export.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct drape_sim drape_sim;

/* Parses `scene_json` (the scene file format) and sets up the simulation on `backend`
 * ("auto", "cpu", "opencl", "cuda"; NULL: the scene's choice). Relative particle "file"
 * paths resolve against the working directory. NULL on failure. */
DRAPE_API drape_sim* drape_create(const char* scene_json, const char* backend);

/* drape_create with a precision ("float32", "float64"; NULL: the scene's choice) and the
 * folder relative mesh and point files resolve against (NULL: the working directory). */
DRAPE_API drape_sim* drape_create_ex(const char* scene_json, const char* backend, const char* precision, const char* base_dir);

/* Reads the scene file at `path` (relative files it names resolve against its folder)
 * and sets it up as drape_create_ex does. NULL on failure. */
DRAPE_API drape_sim* drape_load(const char* path, const char* backend, const char* precision);

/* "MAJOR.MINOR.PATCH" of the library (not of the header the caller was built with). */
DRAPE_API const char* drape_version(void);

/* The backend ("cpu", "opencl", "cuda") and precision ("float32", "float64") the
 * simulation runs on; "" for NULL. Valid as long as `sim`. */
DRAPE_API const char* drape_backend(const drape_sim* sim);
DRAPE_API const char* drape_precision(const drape_sim* sim);

/* Advances up to `n` steps (n >= 0), stopping early where the scene's run ends
 * (time.steps or time.duration; see drape_done). Stepping a finished run is an error
 * (2). */
DRAPE_API int drape_step(drape_sim* sim, int64_t n);

/* 1 when the run has reached the end the scene sets, else 0 (also for NULL). */
DRAPE_API int drape_done(const drape_sim* sim);

/* Live particles (declared ones plus emitted ones alive now); -1 on error. */
DRAPE_API int64_t drape_particle_count(const drape_sim* sim);

/* Copies positions (x, y, z per particle, in ascending id order) into `xyz`, which
 * holds `capacity` doubles: at least 3 * drape_particle_count(sim), else 2 and nothing
 * is written. drape_copy_velocities likewise. */
DRAPE_API int drape_copy_positions(const drape_sim* sim, double* xyz, int64_t capacity);
DRAPE_API int drape_copy_velocities(const drape_sim* sim, double* xyz, int64_t capacity);

/* Particle ids (ascending, the order of every copy above) into `ids`, which holds
 * `capacity` entries: at least drape_particle_count(sim), else 2. Radii likewise (one
 * double per particle). */
DRAPE_API int drape_copy_ids(const drape_sim* sim, int64_t* ids, int64_t capacity);
DRAPE_API int drape_copy_radii(const drape_sim* sim, double* radii, int64_t capacity);

/* Writes `count` particles by id (any order, each at most once, live particles only):
 * positions, velocities, or external forces in newtons (these replace all earlier ones
 * and stay until the next call; count 0 removes them). `xyz` holds 3 * count doubles. A
 * bad id or a non-finite value is 2 and changes nothing. */
DRAPE_API int drape_set_positions(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count);
DRAPE_API int drape_set_velocities(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count);
DRAPE_API int drape_set_external_forces(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count);

/* The numbers of a stats.json frame record (the README lists them). Counters marked
 * "since" count since the previous drape_get_stats call on this simulation. */
typedef struct drape_stats {
  int64_t step;
  double time, dt;
  double kinetic_energy, potential_energy; /* J; potential: gravity + springs */
  double momentum[3];
  double max_speed;
  int64_t particles;          /* alive */
  int64_t force_evaluations;  /* cumulative */
  int64_t contacts;           /* pairs found by the last broad phase (0 without contacts) */
  int64_t broad_phase_builds; /* since */
  int64_t cg_iterations;      /* since (implicit Euler) */
  double cg_residual;         /* largest since */
  int64_t cg_failures;        /* since */
} drape_stats;

DRAPE_API int drape_get_stats(drape_sim* sim, drape_stats* out);

/* The stats.json numbers that only some runs have. A separate struct, so drape_stats keeps
 * its layout (programs built against it stay valid). */
typedef struct drape_run_stats {
  int64_t rejected_steps;       /* cumulative: adaptive trial steps rejected (0 without adaptive) */
  int has_fluid;                /* 1 when the run has the fluid stage (the three below then count) */
  double density_error_average; /* since: max(rho/rho0 - 1, 0) after each step, averaged */
  double density_error_max;     /* since: the largest of any fluid particle */
  int64_t pressure_iterations;  /* since: the pressure solve's iterations in all */
} drape_run_stats;

/* drape_get_stats and drape_run_stats from one record, so the "since" counters are read
 * (and restarted) once; `extra` may be NULL. */
DRAPE_API int drape_get_run_stats(drape_sim* sim, drape_stats* out, drape_run_stats* extra);

/* Steps taken so far. -1 for NULL. */
DRAPE_API int64_t drape_step_index(const drape_sim* sim);

/* Simulated time in seconds (NaN for NULL). */
DRAPE_API double drape_time(const drape_sim* sim);

/* The message of this thread's last failed call ("" when none failed). Valid until the
 * next failing call on this thread. */
DRAPE_API const char* drape_last_error(void);

/* Frees everything; NULL is allowed. */
DRAPE_API void drape_destroy(drape_sim* sim);

#ifdef __cplusplus
}
#endif

#endif /* DRAPE_DRAPE_C_H */
