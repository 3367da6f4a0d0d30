// Content hashes (XXH3, 128 bits) for cache keys: stable across runs, machines and thread counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace scatree {

struct Hash128 {
  std::uint64_t high = 0;
  std::uint64_t low = 0;

  std::string hex() const;  // 32 lower-case hex digits
  bool operator==(const Hash128& other) const { return high == other.high && low == other.low; }
  bool operator!=(const Hash128& other) const { return !(*this == other); }
  bool operator<(const Hash128& other) const {
    return high != other.high ? high < other.high : low < other.low;
  }
};

// Streams bytes into a 128-bit hash. Each add() is length-prefixed, so ("ab","c") and ("a","bc")
// hash differently.
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;

  Hasher& add(std::string_view bytes);
  Hasher& add(std::uint64_t value);
  Hasher& add(const Hash128& value);
  Hash128 digest() const;

 private:
  void add_raw(std::uint64_t value);
  struct State;
  std::unique_ptr<State> state_;
};

// hash_bytes of all the bytes given to update(), given in pieces: for data too large to hold twice.
class ByteStreamHash {
 public:
  ByteStreamHash();
  ~ByteStreamHash();
  ByteStreamHash(const ByteStreamHash&) = delete;
  ByteStreamHash& operator=(const ByteStreamHash&) = delete;

  void update(const char* bytes, std::size_t size);
  Hash128 digest() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

Hash128 hash_bytes(std::string_view bytes);
// Hash of a file's content; throws RuntimeError naming the file when it cannot be read.
Hash128 hash_file(const std::filesystem::path& path);
// 64-bit hash, e.g. to seed random streams from names.
std::uint64_t hash64(std::string_view bytes);

}  // namespace scatree
