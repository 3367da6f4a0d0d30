// Images in and out: OpenEXR (half-float RGBA, with string and matrix header attributes) and
// 8-bit PNG (libpng), and the tone map between them.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/math.h"

namespace scatree::render {

struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;  // linear, premultiplied alpha, rows from the top
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0.0f) {}
  float* at(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
  const float* at(int x, int y) const { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
};

struct ExrHeader {
  std::map<std::string, std::string> strings;  // e.g. scatree:graph
  std::map<std::string, int> ints;             // e.g. scatree:frame
  bool has_world_to_camera = false;
  Mat44f world_to_camera;                      // the standard worldToCamera attribute
};

// Half-float RGBA, ZIP compressed, written through a temporary file and a rename.
void write_exr(const std::filesystem::path& path, const Image& image, const ExrHeader& header);
// Throws RuntimeError naming the file when it is not a readable EXR.
Image read_exr(const std::filesystem::path& path, ExrHeader* header = nullptr);
// Reads only the header of a complete EXR; false when there is none (missing, damaged, partial).
bool read_exr_header(const std::filesystem::path& path, ExrHeader& header);
// Adds `extra` to a header read from another writer's EXR, dropping what describes that file
// (its channels, windows, compression) and POV-Ray's creation time stamp.
void merge_exr_header(ExrHeader& into, const ExrHeader& extra);

// sRGB 8-bit RGBA (alpha kept), after a filmic-ish tone map x / (1 + x) scaled by `exposure`.
// `text` goes into tEXt chunks (keys of at most 79 Latin-1 characters).
void write_png(const std::filesystem::path& path, const Image& image, double exposure = 1.0,
               const std::map<std::string, std::string>& text = {});
// The tEXt chunk `key` of a PNG, or "" when the file or the chunk is missing.
std::string read_png_text(const std::filesystem::path& path, const std::string& key);

// Reads a PNG as write_png wrote it: the tone map undone, alpha premultiplied. Throws
// RuntimeError naming the file.
Image read_png(const std::filesystem::path& path);

// Frames side by side in a grid `columns` wide (0: about 1.5 times as many columns as rows), each scaled to `tile_width`, over a grey
// checkerboard where they are transparent. Frames of different sizes are scaled alike.
Image contact_sheet(const std::vector<Image>& frames, int columns, int tile_width);

}  // namespace scatree::render
