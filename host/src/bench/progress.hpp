// Progress of a benchmark on stderr: one rewritten line on a terminal ("[tradeoff
// 12/340] chain rk4 float64 cpu dt=1e-3"), nothing when stderr is a file or pipe (CI
// logs stay short); messages (warnings, the summary) always print.
#pragma once

#include <string>

namespace drape::bench {

class Progress {
 public:
  Progress(std::string task, long total, bool enabled);
  ~Progress();
  void step(const std::string& label);  // one unit of work starts
  void add_total(long more) { total_ += more; }
  void message(const std::string& line);  // a whole line, kept on screen
  void finish();

 private:
  std::string task_;
  long total_, done_ = 0;
  bool tty_;
  bool line_open_ = false;
};

}  // namespace drape::bench
