// libdrape_omp_defaults: the default for libgomp's idle threads in every program that
// links libdrape. Between parallel regions libgomp's threads spin for GOMP_SPINCOUNT
// pause loops (300000 by default) before they sleep; on a machine whose cores other
// processes also use, the spinning threads take the cores from the threads with work, and
// drape became 10-50x slower. libgomp reads its settings in its initializer, and ELF runs
// the initializers of a library's dependencies in reverse order of loading: this library
// is a dependency of libdrape listed after libgomp, so its initializer runs before
// libgomp's (and before libdrape's). A user's own OMP_WAIT_POLICY or GOMP_SPINCOUNT is
// left as it is, and so is a libgomp that was loaded and initialized before libdrape.
#include <cstdlib>

#include "omp_defaults/spin_count.hpp"

namespace {

__attribute__((constructor)) void set_omp_defaults() {
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT"))
    ::setenv("GOMP_SPINCOUNT", drape::kDefaultSpinCount, 0);
}

}  // namespace
