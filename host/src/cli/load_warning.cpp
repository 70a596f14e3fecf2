#include "cli/load_warning.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <fstream>

namespace drape::cli {

std::optional<std::string> load_warning(double load, int cores) {
  if (cores < 1 || load < 0.5 * cores) return std::nullopt;
  return fmt::format(
      "drape bench: warning: load average {:.2f} on {} cores: other processes are using this machine, so the "
      "timings below are unreliable (they are recorded in the JSON as load_average); measure on an idle machine",
      load, cores);
}

std::optional<std::string> load_warning_now() {
  std::ifstream in("/proc/loadavg");
  double load = 0.0;
  if (!(in >> load)) return std::nullopt;
  return load_warning(load, static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)));
}

}  // namespace drape::cli
