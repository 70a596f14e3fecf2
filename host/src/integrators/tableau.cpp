#include "integrators/tableau.hpp"

namespace drape {
namespace {

std::vector<double> difference(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> d(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) d[i] = x[i] - y[i];
  return d;
}

}  // namespace

const ButcherTableau& rk4_tableau() {
  static const ButcherTableau t{4, {{}, {0.5}, {0.0, 0.5}, {0.0, 0.0, 1.0}},
                                {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6}, {}, 4, 0, false};
  return t;
}

const ButcherTableau& dopri5_tableau() {
  static const ButcherTableau t = [] {
    ButcherTableau d;
    d.stages = 7;
    d.a = {{},
           {1.0 / 5},
           {3.0 / 40, 9.0 / 40},
           {44.0 / 45, -56.0 / 15, 32.0 / 9},
           {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
           {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
           {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
    d.b = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0.0};
    const std::vector<double> b4 = {5179.0 / 57600,    0.0,           7571.0 / 16695, 393.0 / 640,
                                    -92097.0 / 339200, 187.0 / 2100, 1.0 / 40};
    d.b_error = difference(d.b, b4);
    d.order = 5;
    d.error_order = 4;
    d.fsal = true;
    return d;
  }();
  return t;
}

const ButcherTableau& cash_karp_tableau() {
  static const ButcherTableau t = [] {
    ButcherTableau d;
    d.stages = 6;
    d.a = {{},
           {1.0 / 5},
           {3.0 / 40, 9.0 / 40},
           {3.0 / 10, -9.0 / 10, 6.0 / 5},
           {-11.0 / 54, 5.0 / 2, -70.0 / 27, 35.0 / 27},
           {1631.0 / 55296, 175.0 / 512, 575.0 / 13824, 44275.0 / 110592, 253.0 / 4096}};
    d.b = {37.0 / 378, 0.0, 250.0 / 621, 125.0 / 594, 0.0, 512.0 / 1771};
    const std::vector<double> b4 = {2825.0 / 27648, 0.0, 18575.0 / 48384, 13525.0 / 55296, 277.0 / 14336, 1.0 / 4};
    d.b_error = difference(d.b, b4);
    d.order = 5;
    d.error_order = 4;
    return d;
  }();
  return t;
}

}  // namespace drape
