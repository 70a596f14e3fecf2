#include "bench/plot.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>

#include "output/atomic_file.hpp"

namespace drape::bench {
namespace {

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool usable(const std::pair<double, double>& p, const Panel& panel) {
  if (!std::isfinite(p.first) || !std::isfinite(p.second)) return false;
  if (panel.log_x && p.first <= 0) return false;
  if (panel.log_y && p.second <= 0) return false;
  return true;
}

// The PNG terminal: cairo's (antialiased) where gnuplot has it, else libgd's.
const char* png_terminal() {
  static const char* terminal =
      std::system("gnuplot -e 'set terminal pngcairo' >/dev/null 2>&1") == 0 ? "pngcairo" : "png";
  return terminal;
}

}  // namespace

bool gnuplot_available() {
  static const bool found = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
  return found;
}

std::string line_style(int colour_index, bool dashed, int point_type) {
  // A palette that stays distinct for ~10 families (gnuplot's default repeats at 8).
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  const char* c = colours[static_cast<unsigned>(colour_index) % 10];
  return fmt::format("linespoints lc rgb '{}' lw 1.5 pt {} ps 0.8 dt {}", c, point_type, dashed ? 2 : 1);
}

bool render_figure(const std::filesystem::path& dir, const std::string& name, const Figure& figure) {
  const std::string dat_name = name + ".dat";
  std::string dat, gp;
  gp += fmt::format("# Redraw with: gnuplot {}.gp (in this folder)\n", name);
  gp += fmt::format("set terminal {} size {},{} noenhanced font 'sans,10'\n", png_terminal(),
                    figure.width * static_cast<int>(figure.panels.size()), figure.height);
  gp += fmt::format("set output {}\n", quoted(name + ".png"));
  gp += fmt::format("set multiplot layout 1,{} title {}\n", figure.panels.size(), quoted(figure.title));
  int block = 0;
  for (const Panel& panel : figure.panels) {
    gp += "unset logscale\n";
    if (panel.log_x) gp += "set logscale x\nset format x '1e%L'\n";
    else gp += "set format x '%g'\n";
    if (panel.log_y) gp += "set logscale y\nset format y '1e%L'\n";
    else gp += "set format y '%g'\n";
    gp += "set grid\n";
    gp += fmt::format("set title {}\nset xlabel {}\nset ylabel {}\nset key {} font ',8'\n", quoted(panel.title),
                      quoted(panel.xlabel), quoted(panel.ylabel), panel.legend);
    std::vector<std::string> clauses;
    for (const Series& s : panel.series) {
      std::string rows;
      for (const auto& p : s.points)
        if (usable(p, panel)) rows += fmt::format("{:.10g} {:.10g}\n", p.first, p.second);
      if (rows.empty()) continue;  // gnuplot refuses an empty block
      dat += fmt::format("# {}\n{}\n\n", s.title, rows);
      clauses.push_back(fmt::format("{} index {} using 1:2 with {} title {}", quoted(dat_name), block++, s.style,
                                    quoted(s.title)));
    }
    if (clauses.empty()) {
      gp += "set label 1 'no data' at graph 0.5,0.5 center\nplot NaN notitle\nunset label 1\n";
      continue;
    }
    gp += "plot ";
    for (std::size_t i = 0; i < clauses.size(); ++i) gp += (i ? ", \\\n     " : "") + clauses[i];
    gp += "\n";
  }
  gp += "unset multiplot\n";
  write_file_atomically(dir / dat_name, dat);
  write_file_atomically(dir / (name + ".gp"), gp);
  if (!gnuplot_available()) return false;
  // gnuplot resolves the data file relative to its working directory: run it there.
  const std::string cmd =
      fmt::format("cd {} && gnuplot {} >/dev/null 2>{}", shell_quoted(dir.string()), shell_quoted(name + ".gp"),
                  shell_quoted(name + ".gnuplot.log"));
  const bool ok = std::system(cmd.c_str()) == 0;
  if (ok) std::filesystem::remove(dir / (name + ".gnuplot.log"));
  return ok;
}

}  // namespace drape::bench
