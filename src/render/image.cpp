#include "render/image.h"

#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfRgbaFile.h>
#include <ImfStringAttribute.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"

namespace scatree::render {
namespace fs = std::filesystem;

void write_exr(const fs::path& path, const Image& image, const ExrHeader& header) {
  AtomicFile file(path);
  try {
    Imf::Header h(image.width, image.height);
    h.compression() = Imf::ZIP_COMPRESSION;
    for (const auto& [key, value] : header.strings) h.insert(key, Imf::StringAttribute(value));
    for (const auto& [key, value] : header.ints) h.insert(key, Imf::IntAttribute(value));
    if (header.has_world_to_camera) {
      const Mat44f& m = header.world_to_camera;
      h.insert("worldToCamera", Imf::M44fAttribute(Imath::M44f(m[0][0], m[0][1], m[0][2], m[0][3], m[1][0], m[1][1], m[1][2], m[1][3],
                                                                m[2][0], m[2][1], m[2][2], m[2][3], m[3][0], m[3][1], m[3][2], m[3][3])));
    }
    std::vector<Imf::Rgba> pixels(static_cast<std::size_t>(image.width) * image.height);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      pixels[i] = Imf::Rgba(image.rgba[4 * i], image.rgba[4 * i + 1], image.rgba[4 * i + 2], image.rgba[4 * i + 3]);
    }
    Imf::RgbaOutputFile out(file.temporary_path().c_str(), h, Imf::WRITE_RGBA);
    out.setFrameBuffer(pixels.data(), 1, static_cast<std::size_t>(image.width));
    out.writePixels(image.height);
  } catch (const std::exception& e) {
    throw RuntimeError("cannot write " + path.string() + ": " + e.what());
  }
  file.commit();
}

namespace {
void copy_header(const Imf::Header& from, ExrHeader& header) {
  for (auto it = from.begin(); it != from.end(); ++it) {
    if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) header.strings[it.name()] = s->value();
    if (const auto* n = dynamic_cast<const Imf::IntAttribute*>(&it.attribute())) header.ints[it.name()] = n->value();
    if (const auto* m = dynamic_cast<const Imf::M44fAttribute*>(&it.attribute()); m && std::string(it.name()) == "worldToCamera") {
      header.has_world_to_camera = true;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) header.world_to_camera[r][c] = m->value()[r][c];
    }
  }
}
}  // namespace

bool read_exr_header(const fs::path& path, ExrHeader& header) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    Imf::RgbaInputFile in(path.c_str());
    copy_header(in.header(), header);
    return in.isComplete();
  } catch (const std::exception&) {
    return false;
  }
}

Image read_exr(const fs::path& path, ExrHeader* header) {
  try {
    Imf::RgbaInputFile in(path.c_str());
    const Imath::Box2i window = in.dataWindow();
    Image image(window.max.x - window.min.x + 1, window.max.y - window.min.y + 1);
    std::vector<Imf::Rgba> pixels(static_cast<std::size_t>(image.width) * image.height);
    in.setFrameBuffer(pixels.data() - window.min.x - static_cast<std::ptrdiff_t>(window.min.y) * image.width, 1,
                      static_cast<std::size_t>(image.width));
    in.readPixels(window.min.y, window.max.y);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      image.rgba[4 * i] = pixels[i].r, image.rgba[4 * i + 1] = pixels[i].g;
      image.rgba[4 * i + 2] = pixels[i].b, image.rgba[4 * i + 3] = pixels[i].a;
    }
    if (header) copy_header(in.header(), *header);
    return image;
  } catch (const std::exception& e) {
    throw RuntimeError("cannot read " + path.string() + " as OpenEXR: " + e.what());
  }
}

void merge_exr_header(ExrHeader& into, const ExrHeader& extra) {
  // POV-Ray stamps the wall-clock time in "creation"; dropped, so the same frame gives the same
  // bytes. Attributes the RGBA writer sets itself are not copied either.
  for (const char* own : {"creation", "channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
                          "screenWindowCenter", "screenWindowWidth"}) {
    into.strings.erase(own);
  }
  for (const auto& [k, v] : extra.strings) into.strings[k] = v;
  for (const auto& [k, v] : extra.ints) into.ints[k] = v;
  if (extra.has_world_to_camera) into.has_world_to_camera = true, into.world_to_camera = extra.world_to_camera;
}

namespace {

std::uint8_t to_srgb8(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  const double s = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(s * 255.0));
}

double from_srgb8(std::uint8_t byte) {
  const double s = byte / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

}  // namespace

Image read_png(const fs::path& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    throw RuntimeError("cannot read " + path.string() + " as PNG: " + png.message);
  }
  png.format = PNG_FORMAT_RGBA;
  std::vector<std::uint8_t> bytes(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, bytes.data(), 0, nullptr)) {
    png_image_free(&png);
    throw RuntimeError("cannot read " + path.string() + " as PNG: " + png.message);
  }
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  for (std::size_t i = 0; i < static_cast<std::size_t>(image.width) * image.height; ++i) {
    const double a = bytes[4 * i + 3] / 255.0;
    for (int c = 0; c < 3; ++c) {
      // The inverse of write_png's tone map, so a PNG written again comes back the same.
      const double t = std::min(from_srgb8(bytes[4 * i + c]) / 1.6, 0.999);
      image.rgba[4 * i + c] = static_cast<float>(t / (1.0 - t) * a);
    }
    image.rgba[4 * i + 3] = static_cast<float>(a);
  }
  return image;
}

std::string read_png_text(const fs::path& path, const std::string& key) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return {};
  std::FILE* in = std::fopen(path.c_str(), "rb");
  if (!in) return {};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::string value;
  if (png && info && !setjmp(png_jmpbuf(png))) {
    png_init_io(png, in);
    png_read_info(png, info);
    png_textp texts = nullptr;
    int count = 0;
    png_get_text(png, info, &texts, &count);
    for (int i = 0; i < count; ++i) {
      if (key == texts[i].key) value.assign(texts[i].text, texts[i].text_length);
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(in);
  return value;
}

void write_png(const fs::path& path, const Image& image, double exposure, const std::map<std::string, std::string>& text) {
  AtomicFile file(path);
  std::FILE* out = std::fopen(file.temporary_path().c_str(), "wb");
  if (!out) throw RuntimeError("cannot write " + path.string());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::vector<std::uint8_t> row(static_cast<std::size_t>(image.width) * 4);
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(out);
    throw RuntimeError("cannot write " + path.string() + " as PNG");
  }
  png_init_io(png, out);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGBA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_text> chunks;
  std::vector<std::string> storage;
  storage.reserve(2 * text.size());
  for (const auto& [key, value] : text) {
    storage.push_back(key);
    storage.push_back(value);
    png_text chunk{};
    chunk.compression = PNG_TEXT_COMPRESSION_NONE;
    chunk.key = storage[storage.size() - 2].data();
    chunk.text = storage.back().data();
    chunk.text_length = storage.back().size();
    chunks.push_back(chunk);
  }
  if (!chunks.empty()) png_set_text(png, info, chunks.data(), static_cast<int>(chunks.size()));
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const float* p = image.at(x, y);
      const double a = std::clamp(static_cast<double>(p[3]), 0.0, 1.0);
      for (int c = 0; c < 3; ++c) {
        // Un-premultiply, then tone map.
        const double v = a > 0 ? exposure * p[c] / a : 0.0;
        row[4 * static_cast<std::size_t>(x) + c] = to_srgb8(v / (1.0 + v) * 1.6);
      }
      row[4 * static_cast<std::size_t>(x) + 3] = static_cast<std::uint8_t>(std::lround(a * 255.0));
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(out) != 0) throw RuntimeError("cannot write " + path.string());
  file.commit();
}

Image contact_sheet(const std::vector<Image>& frames, int columns, int tile_width) {
  if (frames.empty()) throw RuntimeError("a contact sheet needs at least one frame");
  if (columns <= 0) columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(frames.size()) * 1.5)));
  columns = std::max(1, std::min(columns, static_cast<int>(frames.size())));
  const Image& first = frames.front();
  const int tile_height = std::max(1, static_cast<int>(std::lround(static_cast<double>(tile_width) * first.height / first.width)));
  const int rows = (static_cast<int>(frames.size()) + columns - 1) / columns;
  constexpr int gap = 2;
  Image sheet(columns * (tile_width + gap) + gap, rows * (tile_height + gap) + gap);
  for (int y = 0; y < sheet.height; ++y)
    for (int x = 0; x < sheet.width; ++x) {
      float* p = sheet.at(x, y);
      p[0] = p[1] = p[2] = 0.02f, p[3] = 1.0f;
    }
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Image& frame = frames[f];
    const int ox = gap + static_cast<int>(f % columns) * (tile_width + gap), oy = gap + static_cast<int>(f / columns) * (tile_height + gap);
    for (int ty = 0; ty < tile_height; ++ty)
      for (int tx = 0; tx < tile_width; ++tx) {
        // Box filter over the source pixels this tile pixel covers.
        const int x0 = tx * frame.width / tile_width, x1 = std::max(x0 + 1, (tx + 1) * frame.width / tile_width);
        const int y0 = ty * frame.height / tile_height, y1 = std::max(y0 + 1, (ty + 1) * frame.height / tile_height);
        double sum[4] = {0, 0, 0, 0};
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 4; ++c) sum[c] += frame.at(x, y)[c];
        const double n = static_cast<double>((x1 - x0) * (y1 - y0));
        const bool light = ((tx / 8) + (ty / 8)) % 2 == 0;
        const double checker = light ? 0.18 : 0.10;
        float* p = sheet.at(ox + tx, oy + ty);
        const double a = sum[3] / n;
        for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(sum[c] / n + checker * (1.0 - a));  // premultiplied over
        p[3] = 1.0f;
      }
  }
  return sheet;
}

}  // namespace scatree::render
