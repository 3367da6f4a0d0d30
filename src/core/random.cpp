#include "core/random.h"

#include <string>

#include "core/hash.h"

namespace scatree {

RandomStream::RandomStream(std::uint64_t seed, std::string_view name) {
  std::string key = std::to_string(seed);
  key += '\0';
  key += name;
  state_ = hash64(key);
}

RandomStream RandomStream::substream(std::uint64_t seed, std::uint64_t index) {
  const std::uint64_t key[2] = {seed, index};
  return RandomStream(hash64(std::string_view(reinterpret_cast<const char*>(key), sizeof(key))));
}

std::uint64_t RandomStream::next_u64() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double RandomStream::uniform() {
  return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0);
}

std::uint64_t RandomStream::uniform_int(std::uint64_t bound) {
  // Lemire's method would be faster; rejection keeps it obviously unbiased.
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % bound;
  std::uint64_t value;
  do {
    value = next_u64();
  } while (value >= limit);
  return value % bound;
}

}  // namespace scatree
