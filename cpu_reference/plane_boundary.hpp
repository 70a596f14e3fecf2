// The density a plane wall lends a fluid particle near it. The wall is taken as layers of
// boundary particles of the fluid's own spacing s behind its surface, at s/2, 3s/2, ...
// (as Akinci et al. 2012 sample walls), each layer summed over the plane in closed form:
// a layer at distance z from the particle adds s · A(z), A(z) = 2π ∫_z^h W(r) r dr (the
// kernel's weight on the plane at z). With the particle at distance d from the surface:
//   share(d) = s Σ_k A(d + s/2 + k s),  d share/dd = −s Σ_k 2π z_k W(z_k)  (z_k < h),
// so it adds ρ0 · share(d) to the density and −slope(d) n to the constraint's gradient
// (n the normal into the fluid). A particle touching a wall on the fluid's lattice then
// gets 0.99997 of its rest density, as one inside does. Without it a wall particle misses
// about 15% of it and the fluid compresses at every wall (a column sinks by about a
// spacing per wall layer). Tabulated once per kernel.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "cpu_reference/sph_kernel.hpp"

namespace drape::reference {

template <typename Real>
class PlaneBoundary {
 public:
  PlaneBoundary(const SmoothingKernel<Real>& w, double spacing) : h_(double(w.h)), s_(spacing) {
    // A(z) from h down: Simpson on each of the fine intervals.
    area_.assign(kSamples + 1, 0.0);
    const double dz = h_ / kSamples;
    const auto f = [&](double r) { return double(w.value(Real(r))) * r; };
    for (int k = kSamples - 1; k >= 0; --k) {
      const double a = k * dz, b = (k + 1) * dz;
      area_[k] = area_[k + 1] + 2.0 * M_PI * (b - a) / 6.0 * (f(a) + 4.0 * f(0.5 * (a + b)) + f(b));
    }
    w_ = [w](double r) { return double(w.value(Real(r))); };
  }
  Real share(Real d) const {
    double sum = 0.0;
    for (double z = std::max(0.0, double(d)) + 0.5 * s_; z < h_; z += s_) sum += s_ * area(z);
    return Real(sum);
  }
  // The layers' normal second moment s Σ_k 2π z_k² W(z_k) (docs/fluids.md, "Boundaries").
  Real moment(Real d) const {
    double sum = 0.0;
    for (double z = std::max(0.0, double(d)) + 0.5 * s_; z < h_; z += s_) sum += s_ * 2.0 * M_PI * z * z * w_(z);
    return Real(sum);
  }
  Real slope(Real d) const {  // −d share/dd
    double sum = 0.0;
    for (double z = std::max(0.0, double(d)) + 0.5 * s_; z < h_; z += s_) sum += s_ * 2.0 * M_PI * z * w_(z);
    return Real(sum);
  }

 private:
  static constexpr int kSamples = 512;
  double area(double z) const {
    const double t = std::clamp(z / h_, 0.0, 1.0) * kSamples;
    const int k = std::min(kSamples - 1, static_cast<int>(t));
    return area_[k] + (t - k) * (area_[k + 1] - area_[k]);
  }
  double h_, s_;
  std::vector<double> area_;
  std::function<double(double)> w_;
};

}  // namespace drape::reference
