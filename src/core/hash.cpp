#include "core/hash.h"

#include <xxhash.h>

#include <cstdio>
#include <fstream>
#include <vector>

#include "core/error.h"

namespace scatree {

// Hasher is a ByteStreamHash of its length-prefixed pieces.
struct Hasher::State {
  ByteStreamHash bytes;
};

std::string Hash128::hex() const {
  char text[33];
  std::snprintf(text, sizeof(text), "%016llx%016llx", static_cast<unsigned long long>(high),
                static_cast<unsigned long long>(low));
  return text;
}

Hasher::Hasher() : state_(std::make_unique<State>()) {}
Hasher::~Hasher() = default;

Hasher& Hasher::add(std::string_view bytes) {
  add_raw(bytes.size());
  state_->bytes.update(bytes.data(), bytes.size());
  return *this;
}

Hasher& Hasher::add(std::uint64_t value) {
  add_raw(sizeof(value));
  add_raw(value);
  return *this;
}

Hasher& Hasher::add(const Hash128& value) {
  add(value.high);
  return add(value.low);
}

void Hasher::add_raw(std::uint64_t value) {
  char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>(static_cast<unsigned char>(value >> (8 * i)));
  state_->bytes.update(bytes, sizeof(bytes));
}

Hash128 Hasher::digest() const { return state_->bytes.digest(); }

struct ByteStreamHash::State {
  XXH3_state_t* xxh = XXH3_createState();
  ~State() { XXH3_freeState(xxh); }
};

ByteStreamHash::ByteStreamHash() : state_(std::make_unique<State>()) { XXH3_128bits_reset(state_->xxh); }
ByteStreamHash::~ByteStreamHash() = default;

void ByteStreamHash::update(const char* bytes, std::size_t size) { XXH3_128bits_update(state_->xxh, bytes, size); }

Hash128 ByteStreamHash::digest() const {
  const XXH128_hash_t h = XXH3_128bits_digest(state_->xxh);
  return {h.high64, h.low64};
}

Hash128 hash_bytes(std::string_view bytes) {
  const XXH128_hash_t h = XXH3_128bits(bytes.data(), bytes.size());
  return {h.high64, h.low64};
}

Hash128 hash_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RuntimeError("cannot read " + path.string() + ": no such file or not readable");
  std::vector<char> buffer(1 << 20);
  XXH3_state_t* state = XXH3_createState();
  XXH3_128bits_reset(state);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    XXH3_128bits_update(state, buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  const bool failed = in.bad();
  const XXH128_hash_t h = XXH3_128bits_digest(state);
  XXH3_freeState(state);
  if (failed) throw RuntimeError("cannot read " + path.string());
  return {h.high64, h.low64};
}

std::uint64_t hash64(std::string_view bytes) { return XXH3_64bits(bytes.data(), bytes.size()); }

}  // namespace scatree
