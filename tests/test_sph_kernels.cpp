// The SPH kernels (cpu_reference/sph_kernel.hpp): each integrates to 1 (radially and as a
// fine 3-D lattice sum), its gradient equals central finite differences of its value, and
// a plane's closed-form share (plane_boundary.hpp) equals the lattice it stands for.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cpu_reference/plane_boundary.hpp"
#include "cpu_reference/sph_common.hpp"
#include "cpu_reference/sph_kernel.hpp"

namespace drape {
namespace {

using reference::SmoothingKernel;
using V3 = Eigen::Vector3d;

class SphKernels : public ::testing::TestWithParam<SphKernel> {};

TEST_P(SphKernels, IntegrateToOne) {
  const SmoothingKernel<double> w(GetParam(), 0.1);
  // 4π ∫_0^h r² W(r) dr by Simpson on 2000 intervals (the cubic's pieces meet at h/2, a node).
  const int m = 2000;
  const double dr = w.h / m;
  double radial = 0.0;
  for (int k = 0; k <= m; ++k) {
    const double r = k * dr, weight = (k == 0 || k == m) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    radial += weight * 4.0 * M_PI * r * r * w.value(r);
  }
  EXPECT_NEAR(radial * dr / 3.0, 1.0, 1e-9);
  // Σ W dx³ over a lattice of spacing h/24: a check in 3-D that assumes no symmetry.
  const int n = 24;
  const double dx = w.h / n;
  double lattice = 0.0;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) lattice += w.value(dx * std::sqrt(double(i * i + j * j + k * k)));
  EXPECT_NEAR(lattice * dx * dx * dx, 1.0, 1e-3);
  EXPECT_EQ(w.value(w.h), 0.0);
  EXPECT_EQ(w.value(1.5 * w.h), 0.0);
}

TEST_P(SphKernels, GradientEqualsFiniteDifferences) {
  const SmoothingKernel<double> w(GetParam(), 0.1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  const double step = 1e-7, peak = w.gradient(V3(0.03, 0.0, 0.0)).norm();
  int inside = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const V3 x(u(rng), u(rng), u(rng));
    if (x.norm() < w.h) ++inside;
    V3 fd;
    for (int a = 0; a < 3; ++a) {
      V3 e = V3::Zero();
      e[a] = step;
      fd[a] = (w.value((x + e).norm()) - w.value((x - e).norm())) / (2.0 * step);
    }
    EXPECT_LT((w.gradient(x) - fd).norm(), 1e-6 * peak) << "at " << x.transpose();
  }
  EXPECT_GT(inside, 100);
  EXPECT_EQ(w.gradient(V3::Zero()).norm(), 0.0);
}

// A particle at distance d from a plane, on a lattice of spacing s filling the half space
// in front of it: the plane's share equals the sum over the lattice sites behind the plane.
TEST_P(SphKernels, PlaneShareEqualsTheLatticeBehindIt) {
  const double s = 0.02, h = (GetParam() == SphKernel::Wendland ? 3.0 : 2.0) * s;
  const SmoothingKernel<double> w(GetParam(), h);
  const reference::PlaneBoundary<double> wall(w, s);
  for (double d : {0.5 * s, 0.8 * s, 1.3 * s, 2.0 * s}) {
    // The layers at z = −s/2, −3s/2, ... (the plane at z = 0), sampled finely in x and y
    // (the share is an area integral over each layer, spacing s across layers).
    const int fine = 8, reach = static_cast<int>(std::ceil(h / s)) * fine;
    double lattice = 0.0;
    for (double z = -0.5 * s; d - z < h; z -= s)
      for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
          lattice += w.value(V3(i * s / fine, j * s / fine, d - z).norm()) * s * (s / fine) * (s / fine);
    EXPECT_NEAR(wall.share(d), lattice, 2e-3 * lattice + 1e-9) << "d = " << d;
  }
}

// The walls' depth term (fluid.wall_pressure "hydrostatic"): boundary particles behind
// the plane whose pressure exceeds the particle's by ρ0 g·(x_b − x_i) push it by
// −Σ_b V_b (g·(x_b − x_i)) ∇W(x_i − x_b); summed over the layers (sampled finely in the
// plane, as above) for a gravity with parts along and across the wall, it equals the
// closed form −(moment g_n n + share g_t). For a floor that is the share of the particle's
// weight the missing neighbours would carry; for a side wall, the vertical gradient its
// truncated kernel misses.
TEST_P(SphKernels, WallDepthTermEqualsTheLatticeBehindIt) {
  const double s = 0.02, h = (GetParam() == SphKernel::Wendland ? 3.0 : 2.0) * s;
  const SmoothingKernel<double> w(GetParam(), h);
  const reference::PlaneBoundary<double> wall(w, s);
  const V3 g(-3.0, -9.0, 1.5), n(0, 0, 1);  // the plane z = 0, the fluid above it
  for (double d : {0.5 * s, 0.8 * s, 1.3 * s, 2.0 * s}) {
    const int fine = 8, reach = static_cast<int>(std::ceil(h / s)) * fine;
    const V3 xi(0, 0, d);
    V3 lattice = V3::Zero();
    for (double z = -0.5 * s; d - z < h; z -= s)
      for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j) {
          const V3 xb(i * s / fine, j * s / fine, z);
          lattice -= s * (s / fine) * (s / fine) * g.dot(xb - xi) * w.gradient(xi - xb);
        }
    reference::sph::WallShare<double> solid;
    solid.share = wall.share(d), solid.slope = wall.slope(d), solid.moment = wall.moment(d), solid.normal = n;
    const V3 closed = solid.hydrostatic(g);
    EXPECT_LT((closed - lattice).norm(), 2e-3 * lattice.norm() + 1e-9) << "d = " << d << ": " << closed.transpose()
                                                                      << " against " << lattice.transpose();
    if (d < s) {
      EXPECT_GT(lattice.norm(), 0.05 * g.norm()) << "the wall carries a real share at d = " << d;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(, SphKernels, ::testing::Values(SphKernel::Cubic, SphKernel::Wendland),
                         [](const ::testing::TestParamInfo<SphKernel>& kernel) {
                           return std::string(kernel.param == SphKernel::Cubic ? "Cubic" : "Wendland");
                         });

}  // namespace
}  // namespace drape
