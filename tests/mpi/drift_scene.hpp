// The pile the load-balance and checkpoint tests share (tests/mpi/drift_scene.json, also
// read by check_mpi_checkpoint.py): two blocks of 78 touching spheres in free space, the
// rear one (5 m/s) running into the front one (3 m/s). The whole pile drifts 0.24 m along
// +x in 120 steps, so a cut made at its initial median leaves most particles on the right.
#pragma once

#include <string>

#include "drape/scene_io.hpp"

namespace drape::mpi {

inline Scene drift_scene(Integrator integrator) {
  Scene scene = load_scene_file(DRAPE_MPI_TEST_DIR "/drift_scene.json");
  scene.time.integrator = integrator;
  return scene;
}

}  // namespace drape::mpi
