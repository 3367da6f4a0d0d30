#include "io/ply_reader.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "io/input.h"

namespace scatree::io {
namespace {

struct TypeName {
  const char* name;
  PlyType type;
};
constexpr TypeName kTypeNames[] = {
    {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},      {"uchar", PlyType::kUint8},
    {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
    {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},  {"int", PlyType::kInt32},
    {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
    {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
    {"float64", PlyType::kFloat64},
};

bool type_named(std::string_view word, PlyType& type) {
  for (const TypeName& entry : kTypeNames) {
    if (word == entry.name) {
      type = entry.type;
      return true;
    }
  }
  return false;
}

const char* type_name(PlyType type) {
  for (const TypeName& entry : kTypeNames) {
    if (entry.type == type) return entry.name;
  }
  return "?";
}

std::size_t size_of(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

bool is_integer(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

// The range of an integer type, for ASCII values.
void integer_range(PlyType type, std::int64_t& low, std::int64_t& high) {
  switch (type) {
    case PlyType::kInt8: low = -128, high = 127; return;
    case PlyType::kUint8: low = 0, high = 255; return;
    case PlyType::kInt16: low = -32768, high = 32767; return;
    case PlyType::kUint16: low = 0, high = 65535; return;
    case PlyType::kInt32: low = std::numeric_limits<std::int32_t>::min(), high = std::numeric_limits<std::int32_t>::max(); return;
    case PlyType::kUint32: low = 0, high = std::numeric_limits<std::uint32_t>::max(); return;
    default: low = high = 0; return;
  }
}

template <class T>
double load(const unsigned char* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return static_cast<double>(value);
}

double decode(const char* data, PlyType type, bool swap) {
  unsigned char bytes[8];
  const std::size_t size = size_of(type);
  std::memcpy(bytes, data, size);
  if (swap) std::reverse(bytes, bytes + size);
  switch (type) {
    case PlyType::kInt8: return load<std::int8_t>(bytes);
    case PlyType::kUint8: return load<std::uint8_t>(bytes);
    case PlyType::kInt16: return load<std::int16_t>(bytes);
    case PlyType::kUint16: return load<std::uint16_t>(bytes);
    case PlyType::kInt32: return load<std::int32_t>(bytes);
    case PlyType::kUint32: return load<std::uint32_t>(bytes);
    case PlyType::kFloat32: return load<float>(bytes);
    case PlyType::kFloat64: return load<double>(bytes);
  }
  return 0.0;
}

constexpr bool kHostIsBigEndian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;

// Which value a read is for, spelled out only for an error: "property 'x' of vertex 3".
struct ValueOf {
  const PlyElement& element;
  const PlyProperty& property;
  std::uint64_t item;
  bool length;

  std::string text() const {
    return std::string(length ? "the length of " : "") + "property '" + property.name + "' of " + element.name +
           " " + std::to_string(item);
  }
};

// The body, value by value: binary at a byte offset, or ASCII word by word with line numbers.
class BodyReader {
 public:
  BodyReader(std::string_view body, bool ascii, bool swap, int first_line, const std::string& name)
      : body_(body), ascii_(ascii), swap_(swap), line_(first_line), name_(name) {}

  double next(PlyType type, const ValueOf& what) {
    if (!ascii_) {
      const std::size_t size = size_of(type);
      if (body_.size() - at_ < size) throw RuntimeError(name_ + ": the file ends before " + what.text());
      const double value = decode(body_.data() + at_, type, swap_);
      at_ += size;
      return value;
    }
    const std::string_view word = next_ascii_word();
    if (word.empty()) throw RuntimeError(where() + "the file ends before " + what.text());
    if (is_integer(type)) {
      std::int64_t value = 0, low = 0, high = 0;
      integer_range(type, low, high);
      if (!parse_integer(word, value) || value < low || value > high) {
        throw RuntimeError(where() + "expected a " + type_name(type) + " for " + what.text() + ", got " +
                           quote_word(word));
      }
      return static_cast<double>(value);
    }
    double value = 0.0;
    if (!parse_number(word, value)) {
      throw RuntimeError(where() + "expected a number for " + what.text() + ", got " + quote_word(word));
    }
    return value;
  }

  // How many values of `type` the rest of the body can hold at most.
  std::uint64_t room_for(PlyType type) const {
    const std::size_t left = body_.size() - at_;
    return ascii_ ? (left + 1) / 2 : left / size_of(type);
  }

 private:
  std::string_view next_ascii_word() {
    while (at_ < body_.size()) {
      const char c = body_[at_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
        break;
      }
      ++at_;
    }
    const std::size_t start = at_;
    while (at_ < body_.size() && !std::strchr(" \t\r\n\f\v", body_[at_])) ++at_;
    return body_.substr(start, at_ - start);
  }

  std::string where() const { return name_ + ":" + std::to_string(line_) + ": "; }

  std::string_view body_;
  std::size_t at_ = 0;
  bool ascii_;
  bool swap_;
  int line_;
  const std::string& name_;
};

}  // namespace

int PlyElement::find(std::string_view property) const {
  for (std::size_t p = 0; p < properties.size(); ++p) {
    if (properties[p].name == property) return static_cast<int>(p);
  }
  return -1;
}

PlyFile::PlyFile(std::string_view bytes, std::string name) : name_(std::move(name)) {
  TextLines lines(bytes);
  auto fail = [&](const std::string& what) {
    throw RuntimeError(name_ + ":" + std::to_string(lines.number()) + ": " + what);
  };
  std::string_view line, word;
  if (!lines.next(line) || !next_word(line, word) || word != "ply" || next_word(line, word)) {
    fail("not a PLY file: it does not start with a 'ply' line");
  }
  bool has_format = false;
  while (true) {
    if (!lines.next(line)) fail("the header has no end_header line");
    std::string_view keyword;
    if (!next_word(line, keyword)) continue;
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string_view format;
      next_word(line, format);
      if (format == "ascii") format_ = Format::kAscii;
      else if (format == "binary_little_endian") format_ = Format::kBinaryLittleEndian;
      else if (format == "binary_big_endian") format_ = Format::kBinaryBigEndian;
      else fail("unknown format " + quote_word(format) + ", expected ascii, binary_little_endian or binary_big_endian");
      has_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      std::string_view element_name, count;
      if (!next_word(line, element_name) || !next_word(line, count) || !parse_count(count, element.count)) {
        fail("expected 'element NAME COUNT'");
      }
      element.name = element_name;
      elements_.push_back(std::move(element));
    } else if (keyword == "property") {
      if (elements_.empty()) fail("a property before any element");
      PlyProperty property;
      std::string_view type, property_name;
      if (!next_word(line, type)) fail("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
      if (type == "list") {
        std::string_view count_type;
        property.is_list = true;
        if (!next_word(line, count_type) || !next_word(line, type)) fail("expected 'property list COUNT_TYPE TYPE NAME'");
        if (!type_named(count_type, property.count_type) || !is_integer(property.count_type)) {
          fail("a list length must have an integer type, got " + quote_word(count_type));
        }
      }
      if (!type_named(type, property.type)) fail("unknown property type " + quote_word(type));
      if (!next_word(line, property_name)) fail("the property has no name");
      property.name = property_name;
      elements_.back().properties.push_back(std::move(property));
    } else {
      fail("unknown header line " + quote_word(keyword));
    }
  }
  if (!has_format) fail("the header has no format line");
  body_ = bytes.substr(bytes.size() - lines.bytes_left());
  body_line_ = lines.number() + 1;

  // The least each item takes (a word each in ASCII; empty lists in binary) bounds every count.
  const bool ascii = format_ == Format::kAscii;
  const std::uint64_t room = ascii ? (body_.size() + 1) / 2 : body_.size();
  std::uint64_t used = 0;
  for (const PlyElement& element : elements_) {
    std::uint64_t least = 0;
    for (const PlyProperty& property : element.properties) {
      least += ascii ? 1 : size_of(property.is_list ? property.count_type : property.type);
    }
    if (least > 0 && element.count > (room - used) / least) {
      throw RuntimeError(name_ + ": the header promises " + std::to_string(element.count) + " " + element.name +
                         " items, more than the " + std::to_string(body_.size()) + " bytes after it can hold");
    }
    used += element.count * least;
  }
}

int PlyFile::find(std::string_view element) const {
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    if (elements_[e].name == element) return static_cast<int>(e);
  }
  return -1;
}

std::vector<std::vector<PlyColumn>> PlyFile::read(const std::vector<std::vector<int>>& keep) const {
  const bool swap = format_ != Format::kAscii && (format_ == Format::kBinaryBigEndian) != kHostIsBigEndian;
  BodyReader reader(body_, format_ == Format::kAscii, swap, body_line_, name_);
  std::vector<std::vector<PlyColumn>> columns(elements_.size());
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const PlyElement& element = elements_[e];
    // column_of[p]: where property p goes, or -1 when it is not kept.
    std::vector<int> column_of(element.properties.size(), -1);
    if (e < keep.size()) {
      columns[e].resize(keep[e].size());
      for (std::size_t k = 0; k < keep[e].size(); ++k) {
        const int p = keep[e][k];
        column_of.at(static_cast<std::size_t>(p)) = static_cast<int>(k);
        // The header's counts were checked against the file's size, so this is bounded by it.
        if (element.properties[static_cast<std::size_t>(p)].is_list) {
          columns[e][k].starts.reserve(element.count + 1);
          columns[e][k].starts.push_back(0);
        } else {
          columns[e][k].values.reserve(element.count);
        }
      }
    }
    if (element.properties.empty()) continue;
    for (std::uint64_t item = 0; item < element.count; ++item) {
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        PlyColumn* column = column_of[p] < 0 ? nullptr : &columns[e][static_cast<std::size_t>(column_of[p])];
        if (!property.is_list) {
          const double value = reader.next(property.type, {element, property, item, false});
          if (column) column->values.push_back(value);
          continue;
        }
        const double length = reader.next(property.count_type, {element, property, item, true});
        if (length < 0 || static_cast<std::uint64_t>(length) > reader.room_for(property.type)) {
          throw RuntimeError(name_ + ": " + ValueOf{element, property, item, true}.text() + " is " +
                             std::to_string(static_cast<std::int64_t>(length)) +
                             ", more values than the rest of the file can hold");
        }
        const auto n = static_cast<std::uint64_t>(length);
        for (std::uint64_t v = 0; v < n; ++v) {
          const double value = reader.next(property.type, {element, property, item, false});
          if (column) column->values.push_back(value);
        }
        if (column) column->starts.push_back(column->values.size());
      }
    }
  }
  return columns;
}

}  // namespace scatree::io
