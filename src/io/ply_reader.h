// PLY files (ASCII, binary little- or big-endian) read from bytes in memory, for the mesh and
// point readers. Written here rather than taken from CGAL because CGAL's reader allocates what
// the header and each list length claim before reading them: a forged count cost gigabytes.
// Every count and list length is checked against the bytes left before anything is allocated,
// and every error starts with the file's name.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace scatree::io {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;      // of the value, or of each value of a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // of a list's length
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;

  int find(std::string_view property) const;  // its index, or -1
};

// One property's values for every item of its element: values[i] for a scalar; for a list,
// item i's values are values[starts[i]] to values[starts[i + 1] - 1].
struct PlyColumn {
  std::vector<double> values;
  std::vector<std::uint64_t> starts;
};

class PlyFile {
 public:
  // Parses the header of `bytes`, which must outlive the PlyFile. Throws RuntimeError
  // "name:LINE: ..." for a malformed header, and for counts that the bytes after it cannot hold.
  PlyFile(std::string_view bytes, std::string name);

  const std::string& name() const { return name_; }
  const std::vector<PlyElement>& elements() const { return elements_; }
  int find(std::string_view element) const;  // its index, or -1

  // Reads the body, keeping properties keep[e] (indices into elements()[e].properties) of each
  // element e; returns their columns in the same order. Throws RuntimeError for a short or
  // malformed body.
  std::vector<std::vector<PlyColumn>> read(const std::vector<std::vector<int>>& keep) const;

 private:
  enum class Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

  std::string name_;
  std::string_view body_;
  int body_line_ = 0;  // the line the body starts on, for ASCII errors
  Format format_ = Format::kAscii;
  std::vector<PlyElement> elements_;
};

}  // namespace scatree::io
