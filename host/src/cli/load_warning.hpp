// `drape bench`'s warning when other processes load the machine: timings measured beside
// them mean little (a run competes for the cores it is timed on).
#pragma once

#include <optional>
#include <string>

namespace drape::cli {

// The warning for a 1-minute load average `load` on `cores` online cores, or none when
// the machine looks idle enough (below half a core's worth of load per core).
std::optional<std::string> load_warning(double load, int cores);

// load_warning for this machine now (/proc/loadavg; none where it cannot be read).
std::optional<std::string> load_warning_now();

}  // namespace drape::cli
