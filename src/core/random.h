// Seeded random streams. Every random draw in scatree comes from a stream keyed by
// (seed parameter, node name, purpose), never from global state or time, and the generator and
// the conversions are written out here so the numbers are the same with every standard library.
#pragma once

#include <cstdint>
#include <string_view>

namespace scatree {

class RandomStream {
 public:
  // A stream for `seed` and a name (a node name, optionally with a purpose: "tree/wobble").
  RandomStream(std::uint64_t seed, std::string_view name);
  explicit RandomStream(std::uint64_t state) : state_(state) {}
  // Stream number `index` of a family keyed by `seed`: parallel work draws chunk i from
  // substream(seed, i), so results do not depend on which thread drew what. The start is hashed:
  // SplitMix64 streams started at nearby states would be shifted copies of each other.
  static RandomStream substream(std::uint64_t seed, std::uint64_t index);

  std::uint64_t next_u64();  // SplitMix64
  double uniform();          // in [0, 1), 53 random bits
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // Unbiased integer in [0, bound), bound > 0.
  std::uint64_t uniform_int(std::uint64_t bound);

 private:
  std::uint64_t state_;
};

}  // namespace scatree
