#include "volume/level_set.h"

#include <openvdb/io/Stream.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>
#include <vector>
#include <mutex>

#include "core/binary.h"
#include "core/error.h"
#include "core/text.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {

void ensure_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

double LevelSet::voxel_size() const { return grid_->grid->voxelSize()[0]; }

double LevelSet::half_width() const { return grid_->grid->background(); }

std::uint64_t LevelSet::active_voxels() const { return grid_->grid->activeVoxelCount(); }

Bounds LevelSet::bounds() const {
  Bounds bounds;
  const openvdb::CoordBBox box = grid_->grid->evalActiveVoxelBoundingBox();
  if (box.empty()) return bounds;
  const openvdb::Vec3d lo = grid_->grid->indexToWorld(box.min());
  const openvdb::Vec3d hi = grid_->grid->indexToWorld(box.max());
  bounds.min = Vec3d(lo.x(), lo.y(), lo.z());
  bounds.max = Vec3d(hi.x(), hi.y(), hi.z());
  bounds.valid = true;
  return bounds;
}

double LevelSet::volume() const {
  if (grid_->grid->activeVoxelCount() == 0) return 0.0;
  return openvdb::tools::levelSetVolume(*grid_->grid, true);
}

// The cache's level-set form. OpenVDB's own stream trusts the sizes it reads (forged metadata
// allocates gigabytes, a damaged delayed-load mask asserts, damaged topology hangs or leaks), so
// the cache keeps the tree in a form of its own whose every count is checked against the bytes
// left before anything is allocated. It keeps the exact tree: every internal node (empty ones
// too), every tile that is not an inactive background tile, every leaf's mask and values, the
// grid class and the transform, so a grid read back writes the same .vdb bytes as the one saved.
// A leaf whose inactive values are all +-background stores its active values and one sign bit per
// voxel; any other leaf stores all 512 values.
namespace {

constexpr char kLevelSetMagic[8] = {'S', 'C', 'T', 'L', 'S', 'E', 'T', '1'};
using Tree = openvdb::FloatTree;
using Root = Tree::RootNodeType;
using Upper = Root::ChildNodeType;   // 4096^3 voxels
using Lower = Upper::ChildNodeType;  // 128^3 voxels
using Leaf = Lower::ChildNodeType;   // 8^3 voxels
constexpr std::int32_t kCoordLimit = 1 << 30;

template <class T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void put_coord(std::ostream& out, const openvdb::Coord& c) {
  put(out, c.x());
  put(out, c.y());
  put(out, c.z());
}

template <class T>
T take(std::istream& in) {
  T value{};
  in.read(reinterpret_cast<char*>(&value), sizeof(T));
  if (!in) throw RuntimeError("truncated level set data");
  return value;
}

[[noreturn]] void damaged(const std::string& what) { throw RuntimeError("damaged level set data: " + what); }

float take_value(std::istream& in) {
  const float v = take<float>(in);
  if (!std::isfinite(v)) damaged("a value is not finite");
  return v;
}

openvdb::Coord take_coord(std::istream& in, std::int32_t dim) {
  openvdb::Coord c;
  for (int a = 0; a < 3; ++a) {
    const std::int32_t v = take<std::int32_t>(in);
    if (v <= -kCoordLimit || v >= kCoordLimit || v % dim != 0) damaged("a node origin is out of range or not aligned");
    c[a] = v;
  }
  return c;
}

// Reads a count of items of at least `item_bytes` each, checked against the bytes left.
std::uint64_t take_count(std::istream& in, std::uint64_t item_bytes) {
  const auto n = take<std::uint64_t>(in);
  if (n > bytes_left(in) / item_bytes) damaged("a count is larger than the data that follows");
  return n;
}

template <class Node>
void put_tiles(std::ostream& out, const Node& node, float background) {
  std::vector<std::pair<std::uint16_t, std::pair<float, std::uint8_t>>> tiles;
  for (auto it = node.cbeginValueAll(); it; ++it) {
    const bool active = it.isValueOn();
    const float value = *it;
    if (!active && std::memcmp(&value, &background, sizeof(float)) == 0) continue;
    tiles.push_back({static_cast<std::uint16_t>(it.pos()), {value, static_cast<std::uint8_t>(active)}});
  }
  put(out, static_cast<std::uint32_t>(tiles.size()));
  for (const auto& [offset, tile] : tiles) {
    put(out, offset);
    put(out, tile.first);
    put(out, tile.second);
  }
}

template <class Node>
void take_tiles(std::istream& in, Node& node) {
  const auto n = take<std::uint32_t>(in);
  if (n > Node::NUM_VALUES) damaged("a node has more tiles than slots");
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto offset = take<std::uint16_t>(in);
    const float value = take_value(in);
    const auto active = take<std::uint8_t>(in);
    if (offset >= Node::NUM_VALUES || active > 1) damaged("a tile is out of range");
    node.addTile(offset, value, active != 0);
  }
}

void put_leaf(std::ostream& out, const Leaf& leaf, float background) {
  put_coord(out, leaf.origin());
  const auto& mask = leaf.getValueMask();
  for (openvdb::Index w = 0; w < Leaf::NodeMaskType::WORD_COUNT; ++w) put(out, mask.template getWord<std::uint64_t>(w));
  bool signs_only = true;
  std::uint64_t signs[Leaf::NodeMaskType::WORD_COUNT] = {};
  for (openvdb::Index i = 0; i < Leaf::NUM_VALUES; ++i) {
    if (mask.isOn(i)) continue;
    const float v = leaf.getValue(i);
    if (std::memcmp(&v, &background, sizeof(float)) == 0) continue;
    const float negative = -background;
    if (std::memcmp(&v, &negative, sizeof(float)) == 0) {
      signs[i >> 6] |= std::uint64_t{1} << (i & 63);
    } else {
      signs_only = false;
      break;
    }
  }
  put(out, static_cast<std::uint8_t>(signs_only ? 0 : 1));
  if (signs_only) {
    for (std::uint64_t word : signs) put(out, word);
    for (auto it = leaf.cbeginValueOn(); it; ++it) put(out, *it);
  } else {
    out.write(reinterpret_cast<const char*>(leaf.buffer().data()), sizeof(float) * Leaf::NUM_VALUES);
  }
}

std::unique_ptr<Leaf> take_leaf(std::istream& in, float background) {
  const openvdb::Coord origin = take_coord(in, static_cast<std::int32_t>(Leaf::DIM));
  auto leaf = std::make_unique<Leaf>(origin, background, false);
  std::uint64_t words[Leaf::NodeMaskType::WORD_COUNT];
  for (auto& word : words) word = take<std::uint64_t>(in);
  const auto mode = take<std::uint8_t>(in);
  if (mode > 1) damaged("unknown leaf encoding");
  if (mode == 0) {
    std::uint64_t signs[Leaf::NodeMaskType::WORD_COUNT];
    for (auto& word : signs) word = take<std::uint64_t>(in);
    for (openvdb::Index i = 0; i < Leaf::NUM_VALUES; ++i) {
      const bool on = (words[i >> 6] >> (i & 63)) & 1;
      const bool negative = (signs[i >> 6] >> (i & 63)) & 1;
      if (on) {
        leaf->setValueOn(i, take_value(in));
      } else if (negative) {
        leaf->setValueOnly(i, -background);
      }
    }
  } else {
    for (openvdb::Index i = 0; i < Leaf::NUM_VALUES; ++i) {
      const float v = take_value(in);
      if ((words[i >> 6] >> (i & 63)) & 1) leaf->setValueOn(i, v); else leaf->setValueOnly(i, v);
    }
  }
  return leaf;
}

// The transform as OpenVDB writes it (the map's type name, then its fixed-size values); the name
// is checked against the registered linear maps before OpenVDB reads it.
void put_transform(std::ostream& out, const openvdb::math::Transform& transform) {
  std::ostringstream blob;
  transform.write(blob);
  const std::string bytes = blob.str();
  put(out, static_cast<std::uint32_t>(bytes.size()));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

openvdb::math::Transform::Ptr take_transform(std::istream& in) {
  const auto size = take<std::uint32_t>(in);
  if (size < 4 || size > 1024) damaged("the transform has an implausible size");
  std::string bytes(size, '\0');
  in.read(bytes.data(), size);
  if (!in) throw RuntimeError("truncated level set data");
  std::uint32_t name_size = 0;
  std::memcpy(&name_size, bytes.data(), sizeof(name_size));
  if (name_size > size - 4) damaged("the transform's map name is too long");
  const std::string name = bytes.substr(4, name_size);
  static const char* const kLinear[] = {"AffineMap", "UniformScaleMap", "UniformScaleTranslateMap", "ScaleMap",
                                        "ScaleTranslateMap", "TranslationMap", "UnitaryMap"};
  if (std::find(std::begin(kLinear), std::end(kLinear), name) == std::end(kLinear)) {
    damaged("the transform is not a linear map");
  }
  std::istringstream blob(bytes);
  openvdb::io::setCurrentVersion(blob);
  auto transform = openvdb::math::Transform::createLinearTransform();
  transform->read(blob);
  if (!blob) damaged("the transform is truncated");
  const openvdb::Vec3d voxel = transform->voxelSize();
  if (!(voxel.x() > 0 && voxel.y() > 0 && voxel.z() > 0) || !std::isfinite(voxel.x() * voxel.y() * voxel.z())) {
    damaged("the voxel size is not positive and finite");
  }
  return transform;
}

}  // namespace

void LevelSet::save(std::ostream& out) const {
  const openvdb::FloatGrid& grid = *grid_->grid;
  const Tree& tree = grid.tree();
  const float background = tree.background();
  out.write(kLevelSetMagic, sizeof(kLevelSetMagic));
  put(out, static_cast<std::uint8_t>(grid.getGridClass()));
  put(out, background);
  put_transform(out, grid.transform());

  const Root& root = tree.root();
  std::vector<const Upper*> uppers;
  std::vector<const Lower*> lowers;
  std::vector<const Leaf*> leaves;
  for (auto it = root.cbeginChildOn(); it; ++it) uppers.push_back(&*it);
  for (const Upper* upper : uppers) {
    for (auto it = upper->cbeginChildOn(); it; ++it) lowers.push_back(&*it);
  }
  for (const Lower* lower : lowers) {
    for (auto it = lower->cbeginChildOn(); it; ++it) leaves.push_back(&*it);
  }
  std::uint64_t root_tiles = 0;
  for (auto it = root.cbeginValueAll(); it; ++it) ++root_tiles;
  put(out, root_tiles);
  for (auto it = root.cbeginValueAll(); it; ++it) {
    put_coord(out, it.getCoord());
    put(out, static_cast<float>(*it));
    put(out, static_cast<std::uint8_t>(it.isValueOn()));
  }
  put(out, static_cast<std::uint64_t>(uppers.size()));
  for (const Upper* upper : uppers) {
    put_coord(out, upper->origin());
    put_tiles(out, *upper, background);
  }
  put(out, static_cast<std::uint64_t>(lowers.size()));
  for (const Lower* lower : lowers) {
    put_coord(out, lower->origin());
    put_tiles(out, *lower, background);
  }
  put(out, static_cast<std::uint64_t>(leaves.size()));
  for (const Leaf* leaf : leaves) put_leaf(out, *leaf, background);
}

LevelSet LevelSet::load(std::istream& in) {
  ensure_openvdb();
  char magic[sizeof(kLevelSetMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kLevelSetMagic, sizeof(magic)) != 0) throw RuntimeError("not level set data");
  const auto grid_class = take<std::uint8_t>(in);
  if (grid_class > openvdb::GRID_STAGGERED) damaged("unknown grid class");
  const float background = take_value(in);
  if (background < 0) damaged("the background is negative");
  auto transform = take_transform(in);

  auto tree = std::make_shared<Tree>(background);
  Root& root = tree->root();
  const std::uint64_t root_tiles = take_count(in, 17);
  for (std::uint64_t i = 0; i < root_tiles; ++i) {
    const openvdb::Coord c = take_coord(in, static_cast<std::int32_t>(Upper::DIM));
    const float value = take_value(in);
    const auto active = take<std::uint8_t>(in);
    if (active > 1) damaged("a tile is out of range");
    root.addTile(c, value, active != 0);
  }
  const std::uint64_t upper_count = take_count(in, 16);
  for (std::uint64_t i = 0; i < upper_count; ++i) {
    auto upper = std::make_unique<Upper>(take_coord(in, static_cast<std::int32_t>(Upper::DIM)), background, false);
    take_tiles(in, *upper);
    root.addChild(upper.release());
  }
  const std::uint64_t lower_count = take_count(in, 16);
  for (std::uint64_t i = 0; i < lower_count; ++i) {
    auto lower = std::make_unique<Lower>(take_coord(in, static_cast<std::int32_t>(Lower::DIM)), background, false);
    take_tiles(in, *lower);
    Upper* parent = root.probeNode<Upper>(lower->origin());
    if (!parent || !parent->addChild(lower.get())) damaged("a node has no parent");
    lower.release();
  }
  const std::uint64_t leaf_count = take_count(in, 12 + 64 + 1 + 64);
  for (std::uint64_t i = 0; i < leaf_count; ++i) {
    std::unique_ptr<Leaf> leaf = take_leaf(in, background);
    Lower* parent = root.probeNode<Lower>(leaf->origin());
    if (!parent || !parent->addChild(leaf.get())) damaged("a leaf has no parent");
    leaf.release();
  }
  auto grid = openvdb::FloatGrid::create(tree);
  grid->setTransform(transform);
  grid->setGridClass(static_cast<openvdb::GridClass>(grid_class));
  return wrap(grid);
}

double sample_distance(const LevelSet& level_set, const Vec3d& position) {
  const auto grid = grid_of(level_set);
  // GridSampler keeps a pointer to the accessor: it must outlive the sampler (ASan found a temporary).
  const openvdb::FloatGrid::ConstAccessor accessor = grid->getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(accessor, grid->transform());
  return sampler.wsSample(openvdb::Vec3d(position.x, position.y, position.z));
}

void check_voxel_budget(double nx, double ny, double nz, std::uint64_t max_voxels, const std::string& what) {
  const double voxels = std::ceil(nx) * std::ceil(ny) * std::ceil(nz);
  if (!(voxels <= static_cast<double>(max_voxels))) {
    throw RuntimeError(what + " would span " + format_number(std::ceil(nx)) + " x " + format_number(std::ceil(ny)) +
                       " x " + format_number(std::ceil(nz)) + " = " + format_number(voxels) +
                       " voxels, over the budget of " + format_number(static_cast<double>(max_voxels)) +
                       " (--max-voxels); use a larger voxel size");
  }
}

void check_voxel_reach(const Vec3d& lo, const Vec3d& hi, double margin, double voxel_size, const std::string& what,
                       double farthest) {
  double reach = 0.0;
  for (int a = 0; a < 3; ++a) reach = std::max({reach, std::fabs(lo[a]) + margin, std::fabs(hi[a]) + margin});
  const double voxels = reach / voxel_size;
  if (!(voxels <= farthest)) {
    throw RuntimeError(what + " reaches " + format_number(std::floor(voxels)) + " voxels from the origin, past the " +
                       format_number(farthest) + " its grid can reach; use a larger voxel size, or move it nearer the origin");
  }
}

}  // namespace scatree::volume
