// Text files of millions of numbers, formatted on every core: items are formatted in chunks in
// parallel and joined in their order, so the bytes are the same at any thread count. Numbers go
// through std::to_chars: floats in the shortest form that reads back to the same float.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <ostream>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

namespace scatree::io {

inline void append_number(std::string& out, float v) {
  char buffer[32];
  out.append(buffer, std::to_chars(buffer, buffer + sizeof(buffer), v).ptr);
}
inline void append_number(std::string& out, long long v) {
  char buffer[24];
  out.append(buffer, std::to_chars(buffer, buffer + sizeof(buffer), v).ptr);
}

// Calls each(text, i) for i in [first, end) in chunks of `grain` items, `chunks` chunks at a time,
// and hands every chunk's text to sink(text) in the items' order.
template <class Each, class Sink>
void chunked_text(std::size_t first, std::size_t end, Each each, Sink sink) {
  constexpr std::size_t kGrain = 8192, kChunks = 64;
  std::vector<std::string> text(kChunks);
  for (std::size_t block = first; block < end; block += kGrain * kChunks) {
    const std::size_t count = std::min(kChunks, (end - block + kGrain - 1) / kGrain);
    tbb::parallel_for(std::size_t(0), count, [&](std::size_t c) {
      std::string& t = text[c];
      t.clear();
      const std::size_t a = block + c * kGrain, b = std::min(end, a + kGrain);
      for (std::size_t i = a; i < b; ++i) each(t, i);
    });
    for (std::size_t c = 0; c < count; ++c) sink(text[c]);
  }
}

template <class Each>
void write_chunked(std::ostream& out, std::size_t count, Each each) {
  chunked_text(0, count, each, [&](const std::string& t) { out.write(t.data(), static_cast<std::streamsize>(t.size())); });
}

}  // namespace scatree::io
