#include "bench/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace drape::bench {

Progress::Progress(std::string task, long total, bool enabled)
    : task_(std::move(task)), total_(total), tty_(enabled && isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() { finish(); }

void Progress::step(const std::string& label) {
  ++done_;
  if (!tty_) return;
  std::string line = fmt::format("[{} {}/{}] {}", task_, done_, total_, label);
  if (line.size() > 110) line.resize(110);
  fmt::print(stderr, "\r\033[K{}", line);  // \033[K: clear the rest of the old line
  std::fflush(stderr);
  line_open_ = true;
}

void Progress::message(const std::string& line) {
  if (line_open_) fmt::print(stderr, "\r\033[K");
  line_open_ = false;
  fmt::print(stderr, "{}\n", line);
}

void Progress::finish() {
  if (line_open_) fmt::print(stderr, "\r\033[K");
  line_open_ = false;
}

}  // namespace drape::bench
