// Philox4x32-10 for the CPU reference and the host (lattice jitter): an independent
// implementation of the generator in kernels/common/dr_rng.h; tests check they agree
// bit for bit. A draw is keyed by a seed and addressed by (index, stream, purpose).
#pragma once

#include <array>
#include <cstdint>

namespace drape::reference {

inline constexpr std::uint32_t kRngPurposeEmit = 0;
inline constexpr std::uint32_t kRngPurposeJitter = 1;
inline constexpr std::uint32_t kRngStreamLattice = 0xFFFFFFFFu;

inline std::array<std::uint32_t, 4> philox4x32_10(std::array<std::uint32_t, 4> ctr,
                                                   std::array<std::uint32_t, 2> key) {
  constexpr std::uint64_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr std::uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    const std::uint64_t p0 = kM0 * ctr[0];
    const std::uint64_t p1 = kM1 * ctr[2];
    ctr = {static_cast<std::uint32_t>(p1 >> 32) ^ ctr[1] ^ key[0], static_cast<std::uint32_t>(p1),
           static_cast<std::uint32_t>(p0 >> 32) ^ ctr[3] ^ key[1], static_cast<std::uint32_t>(p0)};
    key = {key[0] + kW0, key[1] + kW1};
  }
  return ctr;
}

// Four uniforms in (0, 1) with 24 random bits each (exact in float and double).
inline std::array<double, 4> random_uniform4(std::uint64_t seed, std::uint32_t stream, std::uint64_t index,
                                             std::uint32_t purpose) {
  const auto bits = philox4x32_10(
      {static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32), stream, purpose},
      {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)});
  std::array<double, 4> u{};
  for (int k = 0; k < 4; ++k) u[k] = (static_cast<double>(bits[k] >> 8) + 0.5) / 16777216.0;
  return u;
}

}  // namespace drape::reference
