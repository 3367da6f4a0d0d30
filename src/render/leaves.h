// Leaf cards as real polygons in the leaf's outline (no alpha map needed), placed at a skeleton's
// leaf spots or twig tips, with a seeded orientation, size and colour: one prototype mesh per
// shape and one placement per leaf (io::Instances).
#pragma once

#include <string>
#include <vector>

#include "core/math.h"
#include "io/instances.h"
#include "io/mesh.h"
#include "skeleton/skeleton.h"

namespace scatree::render {

// New shapes go at the end, so that the existing ones keep their index and their name.
enum class LeafShape { kEllipse, kLanceolate, kHeart, kMaple, kNeedles, kRound, kFan, kFern, kOak, kGinkgo, kWillow, kTrifoliate, kPalmate };

// The shape names, in enum order: ellipse lanceolate heart maple needles round fan fern oak
// ginkgo willow trifoliate palmate. docs/leaf_shapes.png shows them.
const std::vector<std::string>& leaf_shape_names();
LeafShape leaf_shape_from_name(const std::string& name);  // throws RuntimeError for an unknown name

// Triangles per leaf for the simple shapes unless a graph says otherwise: a 16-triangle ellipse
// still reads as an ellipse at a leaf's size on screen.
constexpr int kDefaultLeafResolution = 16;
constexpr int kMinLeafResolution = 4, kMaxLeafResolution = 512;

// One leaf of length 1 in its own plane: the petiole at the origin, the tip towards +y, the
// width along x, normals +z and UVs (x + 0.5, y). Counter-clockwise seen from +z. Polygons do
// not overlap one another. `resolution` is the triangle count of the simple shapes (ellipse,
// round, lanceolate, heart, fan, willow; ginkgo rounds it down to even); maple takes about
// twice as many (a multiple of its five lobes), oak 20k - 2 for k = max(3, (resolution + 5) / 10)
// (rows on its lobes and sinuses: 58 at 16), fern's sixteen leaflets share it, trifoliate's
// three leaflets take half of it each, with the stalk 3 max(2, resolution / 2) + 2 (26 at 16),
// palmate's seven leaflets and stalk 14 max(2, resolution / 4) + 2 (58 at 16), and needles are
// always seven rhombi (14). The polygon's width is scaled so that its area is the exact shape's
// at every resolution.
io::Mesh leaf_outline(LeafShape shape, int resolution = kDefaultLeafResolution);
// The exact area of the outline leaf_outline approximates (length 1).
double leaf_shape_area(LeafShape shape);

struct LeafSettings {
  std::vector<LeafShape> shapes{LeafShape::kEllipse};  // a spot's type picks one (type mod count)
  enum class Where { kSpots, kTips } where = Where::kSpots;
  int per_spot = 1;                  // leaves at each spot or tip
  double length_min = 0.05, length_max = 0.08;  // world units, times the spot's scale
  Vec3d sun{0, 1, 0};                // direction towards the sun
  double sun_bias = 0.5;             // 0: random facing; 1: faces the sun
  std::vector<Vec3f> palette{Vec3f(0.18f, 0.35f, 0.08f)};  // linear RGB; each tree draws one
  Vec3d hsv_jitter{0.03, 0.1, 0.15}; // per leaf, +/- in hue (turns), saturation and value
  int resolution = kDefaultLeafResolution;  // see leaf_outline
  std::uint64_t seed = 0;
};

// One prototype per shape in `shapes` (named after it) and one instance per leaf: its petiole at
// the spot (moved out by the bark's radius), scaled by its length, facing `n` with its tip along
// the twig. A spot of scale 0 (not grown yet) makes no leaf; each leaf's draws are its own, so
// the others stay as they are. Throws RuntimeError when the skeleton has no spots (Where::kSpots)
// or no nodes.
io::Instances make_leaves(const skeleton::Skeleton& skeleton, const LeafSettings& settings);

Vec3f hsv_to_rgb(const Vec3d& hsv);
Vec3d rgb_to_hsv(const Vec3f& rgb);

}  // namespace scatree::render
