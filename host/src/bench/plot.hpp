// Figures drawn by gnuplot (Debian: gnuplot-nox). drape writes the data (NAME.dat) and
// the script (NAME.gp) beside each other, so a figure can be restyled and redrawn by
// hand; then runs gnuplot to make NAME.png when it is installed. No gnuplot: the data
// and script are still written and the caller says so once.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace drape::bench {

struct Series {
  std::string title;
  std::vector<std::pair<double, double>> points;  // non-finite points are left out
  std::string style = "linespoints";              // gnuplot `with` clause (and lc/dt/pt)
};

struct Panel {
  std::string title, xlabel, ylabel;
  bool log_x = true, log_y = true;
  std::vector<Series> series;
  std::string legend = "outside right top";  // gnuplot `set key` arguments
};

struct Figure {
  std::string title;  // names the device: every figure says where it was measured
  std::vector<Panel> panels;  // side by side
  int width = 1000, height = 650;  // per panel
};

// Writes DIR/NAME.{dat,gp} and, with gnuplot present, DIR/NAME.png. Returns true when
// the PNG was made.
bool render_figure(const std::filesystem::path& dir, const std::string& name, const Figure& figure);

bool gnuplot_available();

// Style helpers: a colour per family (integrator), a dash pattern per variant (precision).
std::string line_style(int colour_index, bool dashed, int point_type = 7);

}  // namespace drape::bench
