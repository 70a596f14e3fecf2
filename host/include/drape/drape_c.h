/* drape's C API: for programs in C and for other languages' foreign-function
 * interfaces. Create a simulation from scene JSON text, step it, copy the particle
 * positions out (in id order), destroy it.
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
