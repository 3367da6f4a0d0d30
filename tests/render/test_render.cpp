// Leaves, images and POV-Ray renders (issue 6), through the real POV-Ray and OpenEXR.
#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <Imath/ImathQuat.h>

#include "core/hash.h"
#include "render/image.h"
#include "render/leaves.h"
#include "render/povray.h"
#include "render/preview.h"
#include "support/support.h"

using namespace scatree;
namespace fs = std::filesystem;

namespace {

double mesh_area(const io::Mesh& m) {
  double area = 0;
  for (const auto& t : m.triangles) {
    const Vec3d a(m.positions[t[0]]), b(m.positions[t[1]]), c(m.positions[t[2]]);
    area += 0.5 * ((b - a) % (c - a)).length();
  }
  return area;
}

// A small leafy tree turning over frames 1-2, rendered at 64x36.
const char* kGraph = R"({
  "format": "scatree-graph/1",
  "vars": {"SEED": 5},
  "frames": [1, 2],
  "nodes": {
    "ball":   {"type": "sphere", "params": {"radius": 0.5, "center": [0, 1.4, 0], "voxel_size": 0.05}},
    "pts":    {"type": "scatter", "inputs": ["ball"], "params": {"count": 400, "seed": "$SEED", "influence_radius": 0.4,
               "kill_distance": 0.1, "leaf_chance": 0.5}},
    "tree":   {"type": "sca_grow", "inputs": {"attractors": "pts"}, "params": {"segment_length": 0.06, "seed": "$SEED"}},
    "radii":  {"type": "pipe_radii", "inputs": ["tree"], "params": {"tip_radius": 0.01}},
    "tubes":  {"type": "vdb_from_skeleton", "inputs": ["radii"], "params": {"voxel_size": 0.012}},
    "mesh":   {"type": "convert_vdb", "inputs": {"volume": "tubes", "skeleton": "radii"}, "params": {"adaptivity": 0.3}},
    "leaf":   {"type": "leaves", "inputs": ["radii"], "params": {"shapes": "ellipse, maple", "size": [0.08, 0.12]}},
    "render": {"type": "rop_povray", "inputs": {"mesh": "mesh", "leaves": "leaf"},
               "params": {"path": "$OUT/turn.$F4.exr", "resolution": [64, 36], "degrees": 90, "seed": "$SEED"}}
  }
})";

class RenderTest : public test::ScratchTest {};


// Inside the exact shape (length 1, petiole at the origin, tip towards +y), written from the
// shapes' definitions, not from the outline code.
bool inside_ellipse(double x, double y, double cx, double cy, double across, double along, double degrees = 0) {
  const double a = radians(degrees), u = (x - cx) * std::cos(a) - (y - cy) * std::sin(a),
               v = (x - cx) * std::sin(a) + (y - cy) * std::cos(a);
  return (u / across) * (u / across) + (v / along) * (v / along) <= 1;
}
// A blade of `length` from (bx, by) turned `degrees` clockwise from +y, of half width
// length * half_width(t) at t along it.
template <class HalfWidth>
bool inside_blade(double x, double y, double bx, double by, double length, double degrees, HalfWidth half_width) {
  const double a = radians(degrees), t = ((x - bx) * std::sin(a) + (y - by) * std::cos(a)) / length,
               across = ((x - bx) * std::cos(a) - (y - by) * std::sin(a)) / length;
  return t >= 0 && t <= 1 && std::fabs(across) <= half_width(t);
}

bool inside_exact(render::LeafShape shape, double x, double y) {
  switch (shape) {
    case render::LeafShape::kEllipse: return inside_ellipse(x, y, 0, 0.5, 0.25, 0.5);
    case render::LeafShape::kRound: return x * x + (y - 0.5) * (y - 0.5) <= 0.25;
    case render::LeafShape::kLanceolate: return y >= 0 && y <= 1 && std::fabs(x) <= 0.9 * y * (1 - y) * (1 - y);
    case render::LeafShape::kHeart: {
      // Cardioid r = 0.5 (1 + cos phi), phi measured from +y.
      const double r = std::hypot(x, y), phi = std::atan2(x, y);
      return r <= 0.5 * (1 + std::cos(phi));
    }
    case render::LeafShape::kFan: {
      const double r = std::hypot(x, y), a = std::atan2(y, x) * 180 / kPi;
      return r <= 1 && a >= 40 && a <= 140;
    }
    case render::LeafShape::kMaple: {
      const double cy = 0.5 * (1 - 0.35), r = std::hypot(x, y - cy), t = std::atan2(y - cy, x);
      return r <= 0.5 * (1 + 0.35 * std::cos(5 * (t - kPi / 2)));
    }
    case render::LeafShape::kNeedles: {
      // Seven rhombi from 0.1 to 1 along -30, -20, ... 30 degrees, 0.04 wide at 0.55.
      for (int j = 0; j < 7; ++j) {
        if (inside_blade(x, y, 0, 0, 1, -30 + 10 * j, [](double t) { return t < 0.1 ? -1.0 : 0.02 * (1 - std::fabs(t - 0.55) / 0.45); })) {
          return true;
        }
      }
      return false;
    }
    case render::LeafShape::kFern: {
      // A rachis 0.02 wide and eight pairs of elliptic leaflets 0.08 tall, 0.44 (1 - i/9) wide.
      if (std::fabs(x) <= 0.01 && y >= 0 && y <= 1) return true;
      for (int i = 0; i < 8; ++i) {
        const double across = 0.22 * (1 - i / 9.0);
        if (inside_ellipse(std::fabs(x), y, 0.01 + across, 0.15 + 0.1 * i, across, 0.04)) return true;
      }
      return false;
    }
    case render::LeafShape::kOak:
      // Obovate envelope 0.65 t^0.75 (1 - t)^0.5 in five lobes a side, sinuses 55% deep.
      return y >= 0 && y <= 1 &&
             std::fabs(x) <= 0.65 * std::pow(y, 0.75) * std::sqrt(1 - y) * (1 - 0.55 * (1 - std::fabs(std::cos(5 * kPi * y))));
    case render::LeafShape::kGinkgo: {
      // A fan of +-75 degrees about the petiole, r = R (1 - 0.3 (phi/75)^6 - 0.3 max(0, 1 - phi/6))
      // (phi in degrees from +y), R putting the notch's shoulders at y = 1.
      const double phi = std::fabs(std::atan2(x, y)) * 180 / kPi;
      const double R = 1 / ((1 - 0.3 * std::pow(6.0 / 75, 6)) * std::cos(radians(6)));
      return phi <= 75 && std::hypot(x, y) <= R * (1 - 0.3 * std::pow(phi / 75, 6) - 0.3 * std::max(0.0, 1 - phi / 6));
    }
    case render::LeafShape::kWillow: return y >= 0 && y <= 1 && std::fabs(x) <= 0.18 * std::sqrt(y) * std::pow(1 - y, 1.5);
    case render::LeafShape::kTrifoliate: {
      // A stalk up to 0.4, through the junction at 0.3; the terminal leaflet 0.28 x 0.6 from 0.4
      // to 1, the laterals 0.22 x 0.52 at +-63 degrees, their bases 0.04 from the junction.
      if (std::fabs(x) <= 0.01 && y >= 0 && y <= 0.4) return true;
      if (inside_ellipse(x, y, 0, 0.7, 0.14, 0.3)) return true;
      const double s = std::sin(radians(63)), c = std::cos(radians(63));
      return inside_ellipse(x, y, 0.3 * s, 0.3 + 0.3 * c, 0.11, 0.26, 63) || inside_ellipse(x, y, -0.3 * s, 0.3 + 0.3 * c, 0.11, 0.26, -63);
    }
    case render::LeafShape::kPalmate: {
      // A stalk up to 0.28; seven leaflets 27 degrees apart whose bases sit 0.03 from the junction
      // at y = 0.25, 0.72 long in the middle and 0.86, 0.64, 0.4 of it outwards, half width
      // 0.38 t (1 - t)^1.5 of their length.
      if (std::fabs(x) <= 0.01 && y >= 0 && y <= 0.28) return true;
      const double relative[4] = {1.0, 0.86, 0.64, 0.4};
      for (int k = -3; k <= 3; ++k) {
        const double a = radians(27 * k);
        if (inside_blade(x, y, 0.03 * std::sin(a), 0.25 + 0.03 * std::cos(a), 0.72 * relative[std::abs(k)], 27 * k,
                         [](double t) { return 0.38 * t * std::pow(1 - t, 1.5); })) {
          return true;
        }
      }
      return false;
    }
  }
  return false;
}

bool inside_mesh(const io::Mesh& m, double x, double y) {
  for (const auto& t : m.triangles) {
    const Vec3f &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    auto edge = [&](const Vec3f& p, const Vec3f& q) { return (q.x - p.x) * (y - p.y) - (q.y - p.y) * (x - p.x); };
    if (edge(a, b) >= 0 && edge(b, c) >= 0 && edge(c, a) >= 0) return true;
  }
  return false;
}

std::vector<render::LeafShape> all_leaf_shapes() {
  std::vector<render::LeafShape> shapes;
  for (std::size_t k = 0; k < render::leaf_shape_names().size(); ++k) shapes.push_back(static_cast<render::LeafShape>(k));
  return shapes;
}
const std::string& leaf_name(render::LeafShape shape) { return render::leaf_shape_names()[static_cast<std::size_t>(shape)]; }

// A region sampled on a 400 x 400 grid over [-1, 1] x [-0.3, 1.1].
template <class Inside>
std::vector<char> sample(const Inside& inside) {
  std::vector<char> cells;
  for (int i = 0; i < 400; ++i) {
    for (int j = 0; j < 400; ++j) cells.push_back(inside(-1 + 2.0 * (i + 0.5) / 400, -0.3 + 1.4 * (j + 0.5) / 400));
  }
  return cells;
}
std::vector<char> sample(const io::Mesh& m) { return sample([&](double x, double y) { return inside_mesh(m, x, y); }); }
std::vector<char> sample(render::LeafShape shape) { return sample([&](double x, double y) { return inside_exact(shape, x, y); }); }

// Intersection over union of two sampled regions.
double overlap(const std::vector<char>& a, const std::vector<char>& b) {
  std::size_t both = 0, either = 0;
  for (std::size_t k = 0; k < a.size(); ++k) both += a[k] && b[k], either += a[k] || b[k];
  return either ? static_cast<double>(both) / either : 0.0;
}

// Whether two counter-clockwise triangles share interior: no edge of either separates them
// (touching along an edge or at a corner is not overlapping).
bool triangles_overlap(const io::Mesh& m, const std::array<std::uint32_t, 3>& s, const std::array<std::uint32_t, 3>& t) {
  for (const auto* tri : {&s, &t}) {
    for (int e = 0; e < 3; ++e) {
      const Vec3d p(m.positions[(*tri)[e]]), q(m.positions[(*tri)[(e + 1) % 3]]);
      const double nx = q.y - p.y, ny = p.x - q.x;  // outward for counter-clockwise
      const auto* other = tri == &s ? &t : &s;
      double nearest = 1e300;
      for (std::uint32_t v : *other) nearest = std::min(nearest, (m.positions[v].x - p.x) * nx + (m.positions[v].y - p.y) * ny);
      if (nearest >= -1e-9 * std::hypot(nx, ny)) return false;
    }
  }
  return true;
}

}  // namespace

TEST(Leaves, EveryShapeHasItsExactAreaAtEveryResolution) {
  for (int resolution : {4, 8, 16, 64}) {
    for (render::LeafShape shape : all_leaf_shapes()) {
      SCOPED_TRACE(leaf_name(shape) + " at " + std::to_string(resolution));
      const io::Mesh outline = render::leaf_outline(shape, resolution);
      ASSERT_FALSE(outline.triangles.empty());
      // Widened to the exact area, so a leaf covers the same at any resolution.
      EXPECT_NEAR(mesh_area(outline), render::leaf_shape_area(shape), 1e-5 * render::leaf_shape_area(shape));
      ASSERT_EQ(outline.normals.size(), outline.positions.size());
      ASSERT_EQ(outline.uvs.size(), outline.positions.size());
      for (std::size_t v = 0; v < outline.positions.size(); ++v) {
        EXPECT_EQ(outline.normals[v], Vec3f(0, 0, 1));
        EXPECT_FLOAT_EQ(outline.uvs[v].x, outline.positions[v].x + 0.5f);
        EXPECT_FLOAT_EQ(outline.uvs[v].y, outline.positions[v].y);
      }
      // Counter-clockwise seen from +z: every face's normal points up.
      for (const auto& t : outline.triangles) {
        const Vec3d a(outline.positions[t[0]]), b(outline.positions[t[1]]), c(outline.positions[t[2]]);
        ASSERT_GT(((b - a) % (c - a)).z, 0.0);
      }
      // Length 1 from the petiole: up to y = 1, down to about the petiole (the heart's and the
      // maple's basal lobes reach below it, to -0.125 and -0.22; needles start 0.1 out), and at
      // most 1.2 to a side (the ginkgo at 4 triangles, widened most).
      const auto [low, high] = std::minmax_element(outline.positions.begin(), outline.positions.end(),
                                                   [](const Vec3f& a, const Vec3f& b) { return a.y < b.y; });
      EXPECT_GE(low->y, -0.25f);
      EXPECT_LE(low->y, 0.1f);
      EXPECT_LE(high->y, 1.0f + 1e-6f);
      EXPECT_GE(high->y, 0.95f);
      for (const Vec3f& p : outline.positions) EXPECT_LE(std::fabs(p.x), 1.2f);
      // No two triangles overlap.
      for (std::size_t i = 0; i < outline.triangles.size(); ++i) {
        for (std::size_t j = i + 1; j < outline.triangles.size(); ++j) {
          ASSERT_FALSE(triangles_overlap(outline, outline.triangles[i], outline.triangles[j])) << "triangles " << i << " and " << j;
        }
      }
    }
  }
  // The overlap test itself: two triangles sharing an edge do not overlap, a third across them does.
  io::Mesh probe;
  probe.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(1, 1, 0), Vec3f(0.2f, 0.2f, 0)};
  EXPECT_FALSE(triangles_overlap(probe, {0, 1, 2}, {1, 3, 2}));
  EXPECT_TRUE(triangles_overlap(probe, {0, 1, 2}, {4, 1, 3}));
  EXPECT_EQ(render::leaf_shape_names().size(), 13u);
  for (render::LeafShape shape : all_leaf_shapes()) EXPECT_EQ(render::leaf_shape_from_name(leaf_name(shape)), shape);
  EXPECT_THROW(render::leaf_shape_from_name("banana"), RuntimeError);
}

TEST(Leaves, EveryShapesAreaMatchesAnIndependentIntegralOfItsDefinition) {
  // The midpoint rule on a 2400 x 1680 grid over [-1, 1] x [-0.3, 1.1] of the exact shape's
  // indicator: independent of both the outline and the closed forms or Simpson's rule. The
  // pieces of a compound leaf must not overlap for their areas to add up.
  for (render::LeafShape shape : all_leaf_shapes()) {
    SCOPED_TRACE(leaf_name(shape));
    const int nx = 2400, ny = 1680;
    const double dx = 2.0 / nx, dy = 1.4 / ny;
    std::size_t inside = 0;
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) inside += inside_exact(shape, -1 + dx * (i + 0.5), -0.3 + dy * (j + 0.5));
    }
    EXPECT_NEAR(inside * dx * dy, render::leaf_shape_area(shape), 1e-3 * render::leaf_shape_area(shape));
  }
}

TEST(Leaves, EveryShapeKeepsItsOutlineAndItsTriangleBudget) {
  using render::LeafShape;
  // Recognisable: the polygon and the exact shape overlap by at least 90% (intersection over
  // union) at the default resolution. Widening moves the leaflets of the compound leaves (fern,
  // palmate) sideways with their own width, so they reach 90% at 64 and 75% at the default.
  for (LeafShape shape : all_leaf_shapes()) {
    SCOPED_TRACE(leaf_name(shape));
    const bool compound = shape == LeafShape::kFern || shape == LeafShape::kPalmate;
    const std::vector<char> exact = sample(shape);
    for (int resolution : {render::kDefaultLeafResolution, 64}) {
      const double shared = overlap(exact, sample(render::leaf_outline(shape, resolution)));
      EXPECT_GT(shared, compound && resolution == render::kDefaultLeafResolution ? 0.75 : 0.9) << "at " << resolution;
    }
  }
  // The triangle counts leaves.h gives, at several resolutions.
  for (int r : {4, 7, 16, 33, 64}) {
    SCOPED_TRACE("resolution " + std::to_string(r));
    auto count = [r](LeafShape shape) { return static_cast<int>(render::leaf_outline(shape, r).triangles.size()); };
    for (LeafShape shape : {LeafShape::kEllipse, LeafShape::kRound, LeafShape::kLanceolate, LeafShape::kHeart, LeafShape::kFan,
                            LeafShape::kWillow}) {
      EXPECT_LE(count(shape), r) << leaf_name(shape);
    }
    EXPECT_EQ(count(LeafShape::kGinkgo), r / 2 * 2);
    EXPECT_LE(count(LeafShape::kMaple), 2 * r + 8);
    EXPECT_EQ(count(LeafShape::kOak), 20 * std::max(3, (r + 5) / 10) - 2);
    EXPECT_EQ(count(LeafShape::kTrifoliate), 3 * std::max(2, r / 2) + 2);
    EXPECT_EQ(count(LeafShape::kPalmate), 14 * std::max(2, r / 4) + 2);
    EXPECT_EQ(count(LeafShape::kNeedles), 14);
  }
}

TEST(Leaves, EachNewShapeDiffersFromEveryOtherShape) {
  // The five shapes after the first eight, against all twelve others: their outlines overlap by
  // less than 75%, or their areas differ by more than 10%.
  const auto shapes = all_leaf_shapes();
  std::vector<std::vector<char>> regions;
  for (render::LeafShape shape : shapes) regions.push_back(sample(render::leaf_outline(shape)));
  for (std::size_t a = 8; a < shapes.size(); ++a) {
    for (std::size_t b = 0; b < shapes.size(); ++b) {
      if (a == b) continue;
      SCOPED_TRACE(leaf_name(shapes[a]) + " against " + leaf_name(shapes[b]));
      const double shared = overlap(regions[a], regions[b]);
      const double area_ratio = render::leaf_shape_area(shapes[a]) / render::leaf_shape_area(shapes[b]);
      EXPECT_TRUE(shared < 0.75 || std::fabs(area_ratio - 1) > 0.1) << "overlap " << shared << ", area ratio " << area_ratio;
    }
  }
}

skeleton::Skeleton leafy_stick() {
  skeleton::Skeleton tree;
  tree.add_node(Vec3d(0, 0, 0), -1, true, 0, 0);
  for (int i = 1; i <= 20; ++i) tree.add_node(Vec3d(0.01 * i, 0.1 * i, 0), i - 1, false, 0, i);
  tree.radius.assign(tree.size(), 0.01f);
  for (int i = 1; i <= 20; ++i) {
    skeleton::LeafSpot spot;
    spot.node = i;
    spot.position = Vec3f(0.01f * i, 0.1f * i, 0);
    spot.type = i % 3;
    tree.leaves.push_back(spot);
  }
  return tree;
}

TEST(Leaves, CardsScaleWithTheirLengthAndFaceTheSun) {
  skeleton::Skeleton tree = leafy_stick();
  render::LeafSettings s;
  s.shapes = {render::LeafShape::kRound};
  s.length_min = s.length_max = 0.2;
  s.sun_bias = 1.0;
  const io::Instances leaves = render::make_leaves(tree, s);
  ASSERT_EQ(leaves.size(), 20u);
  ASSERT_EQ(leaves.prototypes.size(), 1u);
  const io::Mesh flat = io::flatten(leaves);
  EXPECT_NEAR(mesh_area(flat), 20 * 0.04 * render::leaf_shape_area(render::LeafShape::kRound), 1e-4);
  for (const Vec3f& n : flat.normals) EXPECT_NEAR(n.y, 1.0f, 1e-5f);
  ASSERT_EQ(flat.colors.size(), flat.positions.size());
  EXPECT_NEAR(io::instances_area(leaves), mesh_area(flat), 1e-5);
  s.where = render::LeafSettings::Where::kSpots;
  tree.leaves.clear();
  EXPECT_THROW(render::make_leaves(tree, s), RuntimeError);
}

TEST(Leaves, FlatteningPlacesEachPrototypeByItsQuaternionScaleAndPosition) {
  const skeleton::Skeleton tree = leafy_stick();
  render::LeafSettings s;
  s.shapes = {render::LeafShape::kEllipse, render::LeafShape::kHeart, render::LeafShape::kMaple};
  s.per_spot = 3;
  s.sun_bias = 0.3;
  const io::Instances leaves = render::make_leaves(tree, s);
  io::validate_instances(leaves);
  ASSERT_EQ(leaves.size(), 60u);
  ASSERT_EQ(leaves.names, (std::vector<std::string>{"ellipse", "heart", "maple"}));
  const io::Mesh flat = io::flatten(leaves);
  // Independently: Imath's own quaternion-to-matrix (row vectors), scaled, translated.
  std::size_t v = 0;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    EXPECT_EQ(leaves.prototype[i], static_cast<std::uint32_t>(tree.leaves[i / 3].type)) << "a spot's type picks its shape";
    const auto& q = leaves.orientations[i];
    const Imath::M44d rotation = Imath::Quatd(q[3], q[0], q[1], q[2]).toMatrix44();
    const io::Mesh& proto = leaves.prototypes[leaves.prototype[i]];
    for (std::size_t k = 0; k < proto.positions.size(); ++k, ++v) {
      Vec3d p;
      rotation.multDirMatrix(Vec3d(proto.positions[k]) * double(leaves.scales[i]), p);
      p += Vec3d(leaves.positions[i]);
      ASSERT_LT((p - Vec3d(flat.positions[v])).length(), 1e-6) << "leaf " << i << " vertex " << k;
      Vec3d n;
      rotation.multDirMatrix(Vec3d(0, 0, 1), n);
      ASSERT_LT((n - Vec3d(flat.normals[v])).length(), 1e-5);
      ASSERT_EQ(flat.colors[v], leaves.colors[i]);
    }
    // The petiole sits on the bark around the spot it grows from.
    EXPECT_NEAR((Vec3d(leaves.positions[i]) - Vec3d(tree.leaves[i / 3].position)).length(), 0.01, 1e-6);
  }
  EXPECT_EQ(v, flat.positions.size());
}

TEST(Leaves, InstancesRoundTripTheirCacheFormAndRefuseDamage) {
  const io::Instances leaves = render::make_leaves(leafy_stick(), render::LeafSettings{});
  std::stringstream stream;
  io::write_instances_binary(leaves, stream);
  const std::string bytes = stream.str();
  std::stringstream in(bytes);
  const io::Instances back = io::read_instances_binary(in);
  std::stringstream again;
  io::write_instances_binary(back, again);
  EXPECT_EQ(again.str(), bytes);
  for (std::size_t cut : {bytes.size() / 3, bytes.size() - 1}) {
    std::stringstream truncated(bytes.substr(0, cut));
    EXPECT_THROW(io::read_instances_binary(truncated), RuntimeError) << cut;
  }
  // A prototype index out of range, forged in place.
  io::Instances forged = leaves;
  forged.prototype[0] = 7;
  std::stringstream bad;
  io::write_instances_binary(forged, bad);
  std::stringstream bad_in(bad.str());
  EXPECT_THROW(io::read_instances_binary(bad_in), RuntimeError);
}

TEST_F(RenderTest, TwoFramesRenderIntoHalfRgbaExrsWithTheTreeInAlphaAndTheirHeaders) {
  test::write_text(dir_ / "g.json", kGraph);
  const test::Result r = test::run_scatree({"run", (dir_ / "g.json").string(), "--jobs", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<render::Image> frames;
  for (int f : {1, 2}) {
    const fs::path exr = dir_ / "out" / ("turn.000" + std::to_string(f) + ".exr");
    ASSERT_TRUE(fs::exists(exr));
    Imf::InputFile file(exr.c_str());
    for (const char* channel : {"R", "G", "B", "A"}) {
      const Imf::Channel* c = file.header().channels().findChannel(channel);
      ASSERT_NE(c, nullptr) << channel;
      EXPECT_EQ(c->type, Imf::HALF) << channel;
    }
    const auto* graph = file.header().findTypedAttribute<Imf::StringAttribute>("scatree:graph");
    ASSERT_NE(graph, nullptr);
    EXPECT_EQ(graph->value(), hash_file(dir_ / "g.json").hex());
    const auto* frame = file.header().findTypedAttribute<Imf::IntAttribute>("scatree:frame");
    ASSERT_NE(frame, nullptr);
    EXPECT_EQ(frame->value(), f);
    const auto* seed = file.header().findTypedAttribute<Imf::IntAttribute>("scatree:seed");
    ASSERT_NE(seed, nullptr);
    EXPECT_EQ(seed->value(), 5);
    ASSERT_NE(file.header().findTypedAttribute<Imf::StringAttribute>("scatree:camera"), nullptr);
    render::ExrHeader header;
    frames.push_back(render::read_exr(exr, &header));
    ASSERT_TRUE(header.has_world_to_camera);
    EXPECT_EQ(frames.back().width, 64);
    EXPECT_EQ(frames.back().height, 36);
    // The alpha shows the tree and the ground under it: some pixels, not all.
    std::size_t covered = 0, total = 64 * 36;
    for (std::size_t i = 0; i < total; ++i) covered += frames.back().rgba[4 * i + 3] > 0.5f;
    EXPECT_GT(covered, total / 50);
    EXPECT_LT(covered, total * 9 / 10);
  }
  double difference = 0;
  for (std::size_t i = 0; i < frames[0].rgba.size(); ++i) difference += std::fabs(frames[0].rgba[i] - frames[1].rgba[i]);
  EXPECT_GT(difference, 1.0);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "turn.contact.png"));
  // The shared include is gone after the renders; no scene files or POV-Ray temporaries left.
  std::size_t includes = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "out")) {
    includes += e.path().extension() == ".inc";
    EXPECT_NE(e.path().extension(), ".pov") << e.path();
    EXPECT_EQ(e.path().string().find(".pov-"), std::string::npos) << e.path();
  }
  EXPECT_EQ(includes, 0u);
}

TEST_F(RenderTest, InstancedLeavesRenderAsTheirFlattenedMeshFromAFractionOfTheInclude) {
  // The same tree twice: leaves as instances (each shape declared once), and the same leaves
  // flattened into one mesh (a merge of one input takes only meshes).
  std::string graph = kGraph;
  const std::string render_node = R"("render": {"type": "rop_povray", "inputs": {"mesh": "mesh", "leaves": "leaf"},)";
  ASSERT_NE(graph.find(render_node), std::string::npos);
  graph.replace(graph.find(render_node), render_node.size(),
                R"("flat": {"type": "merge", "inputs": ["leaf"]},
    "render": {"type": "rop_povray", "inputs": {"mesh": "mesh", "leaves": "LEAVES"},)");
  std::vector<render::Image> images;
  std::vector<std::uintmax_t> include_bytes;
  for (const char* leaves : {"leaf", "flat"}) {
    std::string g = graph;
    g.replace(g.find("LEAVES"), 6, leaves);
    g.replace(g.find(R"("degrees": 90,)"), 14, R"("degrees": 90, "keep_scene": true,)");
    const fs::path folder = dir_ / leaves;
    fs::create_directories(folder);
    test::write_text(folder / "g.json", g);
    const test::Result r = test::run_scatree({"run", (folder / "g.json").string(), "--frame", "1"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    images.push_back(render::read_exr(folder / "out" / "turn.0001.exr"));
    std::uintmax_t bytes = 0;
    for (const auto& e : fs::directory_iterator(folder / "out")) {
      if (e.path().extension() == ".inc") bytes += fs::file_size(e.path());
    }
    include_bytes.push_back(bytes);
  }
  ASSERT_EQ(images[0].rgba.size(), images[1].rgba.size());
  double difference = 0, alpha = 0;
  for (std::size_t i = 0; i < images[0].rgba.size(); ++i) {
    difference += std::fabs(images[0].rgba[i] - images[1].rgba[i]);
    if (i % 4 == 3) alpha += images[0].rgba[i];
  }
  EXPECT_GT(alpha, 0.02 * 64 * 36);
  // The same picture: the geometry differs only in rounding (a matrix against placed vertices).
  EXPECT_LT(difference / images[0].rgba.size(), 2e-3);
  // The leaves' bytes: the bark is the same in both includes, so the ratio understates the leaves'.
  EXPECT_GT(include_bytes[1], include_bytes[0]);
}

TEST_F(RenderTest, WithoutPovRayTheErrorNamesTheDebianPackage) {
  test::write_text(dir_ / "g.json", kGraph);
  const std::string saved = std::getenv("PATH") ? std::getenv("PATH") : "";
  fs::create_directories(dir_ / "empty");
  setenv("PATH", (dir_ / "empty").c_str(), 1);
  unsetenv("SCATREE_POVRAY");
  const test::Result r = test::run_scatree({"run", (dir_ / "g.json").string(), "--frame", "1"});
  setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("Debian package povray"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("render"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "turn.0001.exr"));
}

TEST_F(RenderTest, APovRayFailureCarriesItsLogAndLeavesNoExr) {
  // A real POV-Ray run on a scene with a syntax error.
  test::write_text(dir_ / "broken.pov", "#version 3.7;\ncamera { location <0,0,-3> look_at 0 }\nsphere { <0,0,0>, 1 pigment { rgb 1 }\nbogus_keyword\n");
  render::FrameScene scene;
  scene.width = 16, scene.height = 16;
  try {
    render::run_povray(dir_ / "broken.pov", dir_ / "broken.exr", scene, {});
    FAIL() << "POV-Ray should have failed";
  } catch (const RuntimeError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("POV-Ray failed"), std::string::npos) << message;
    EXPECT_NE(message.find("povray: "), std::string::npos) << message;
    EXPECT_NE(message.find("broken.pov"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(dir_ / "broken.exr"));
  for (const auto& e : fs::directory_iterator(dir_)) EXPECT_EQ(e.path().filename().string().find(".broken"), std::string::npos) << e.path();
}

TEST_F(RenderTest, TheGroundDiscCatchesAlphaBelowTheTreeUnlessItIsOff) {
  // An octahedron standing on its tip, seen from 35 degrees up: with the ground on, the disc fills
  // the bottom rows with alpha; with it off, they stay clear.
  io::Mesh bark;
  bark.positions = {Vec3f(0, 0, 0), Vec3f(0, 2, 0), Vec3f(0.5f, 1, 0), Vec3f(-0.5f, 1, 0), Vec3f(0, 1, 0.5f), Vec3f(0, 1, -0.5f)};
  bark.triangles = {{0, 2, 4}, {0, 4, 3}, {0, 3, 5}, {0, 5, 2}, {1, 4, 2}, {1, 3, 4}, {1, 5, 3}, {1, 2, 5}};
  render::write_geometry_include(dir_ / "octa.inc", bark, render::LeafGeometry{}, "oak", 0.05);
  double bottom_alpha[2] = {0, 0};
  for (int ground = 0; ground < 2; ++ground) {
    render::FrameScene scene;
    scene.include_name = "octa.inc";
    scene.width = 48, scene.height = 32;
    render::bounding_sphere({&bark}, scene.centre, scene.radius);
    scene.ground = ground == 1;
    scene.ground_y = 0.0;
    render::Orbit orbit;
    orbit.elevation = 35;
    scene.camera = render::orbit_camera(orbit, scene.centre, scene.radius, 1, 1, 1, scene.width, scene.height);
    const fs::path pov = dir_ / ("g" + std::to_string(ground) + ".pov");
    const fs::path exr = dir_ / ("g" + std::to_string(ground) + ".exr");
    render::write_frame_scene(pov, scene);
    render::run_povray(pov, exr, scene, {});
    const render::Image image = render::read_exr(exr);
    for (int y = image.height - 4; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) bottom_alpha[ground] += image.at(x, y)[3];
  }
  EXPECT_LT(bottom_alpha[0], 1.0);                  // no disc: only the tree, which ends above these rows
  EXPECT_GT(bottom_alpha[1], 0.2 * 4 * 48);         // the disc covers a good part of them
}

TEST(Images, ExrRoundTripsHalfPixelsAndAttributes) {
  const fs::path dir = fs::temp_directory_path() / ("scatree-exr-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  render::Image image(5, 3);
  for (std::size_t i = 0; i < image.rgba.size(); ++i) image.rgba[i] = static_cast<float>(i) * 0.25f;
  render::ExrHeader header;
  header.strings["scatree:graph"] = "abc";
  header.ints["scatree:frame"] = 7;
  render::write_exr(dir / "a.exr", image, header);
  render::ExrHeader back;
  const render::Image read = render::read_exr(dir / "a.exr", &back);
  EXPECT_EQ(read.rgba, image.rgba);  // quarters are exact in half floats
  EXPECT_EQ(back.strings["scatree:graph"], "abc");
  EXPECT_EQ(back.ints["scatree:frame"], 7);
  EXPECT_THROW(render::read_exr(dir / "missing.exr"), RuntimeError);
  fs::remove_all(dir);
}

TEST(Images, APngReadBackWritesTheSameBytes) {
  const fs::path dir = fs::temp_directory_path() / ("scatree-png-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  render::Image image(16, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x) {
      float* p = image.at(x, y);
      const float a = x < 4 ? 0.0f : 1.0f;
      p[0] = 0.1f * x * a, p[1] = 0.05f * y * a, p[2] = 0.3f * a, p[3] = a;
    }
  render::write_png(dir / "a.png", image);
  const render::Image back = render::read_png(dir / "a.png");
  ASSERT_EQ(back.width, 16);
  ASSERT_EQ(back.height, 8);
  EXPECT_EQ(back.at(0, 0)[3], 0.0f);
  EXPECT_EQ(back.at(9, 3)[3], 1.0f);
  EXPECT_NEAR(back.at(9, 3)[0], 0.9f, 0.05f);  // within an 8-bit step of the tone curve
  render::write_png(dir / "b.png", back);
  std::ifstream a(dir / "a.png", std::ios::binary), b(dir / "b.png", std::ios::binary);
  const std::string bytes_a((std::istreambuf_iterator<char>(a)), {}), bytes_b((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(bytes_a, bytes_b);
  EXPECT_THROW(render::read_png(dir / "missing.png"), RuntimeError);
  fs::remove_all(dir);
}

TEST(Preview, ABranchCoversTheWidthItsRadiusProjectsTo) {
  skeleton::Skeleton tree;
  tree.add_node(Vec3d(0, 0, 0), -1, true, 0, 0);
  tree.add_node(Vec3d(0, 1, 0), 0, true, 0, 1);
  tree.radius = {0.05f, 0.05f};
  render::PreviewSettings s;
  s.width = 200, s.height = 200;
  render::Orbit orbit;
  orbit.elevation = 0;
  Vec3d centre;
  double radius;
  render::skeleton_bounds(tree, nullptr, centre, radius);
  s.camera = render::orbit_camera(orbit, centre, radius, 1, 1, 1, s.width, s.height);
  const render::Image image = render::render_preview(tree, nullptr, s);
  // The middle row crosses the cylinder at the look-at point's depth.
  const double distance = (s.camera.position - s.camera.look_at).length();
  const double half_view = distance * std::tan(s.camera.horizontal_fov * M_PI / 360.0);
  const double expected = 0.1 / (2 * half_view) * s.width;
  int covered = 0;
  for (int x = 0; x < s.width; ++x) covered += image.at(x, s.height / 2)[3] > 0.5f;
  EXPECT_NEAR(covered, expected, 2.0);
  EXPECT_EQ(image.at(0, 0)[3], 0.0f);
  // Lit: the sun side is brighter than nothing at all.
  EXPECT_GT(image.at(s.width / 2, s.height / 2)[0], 0.0f);
  skeleton::Skeleton bare = tree;
  bare.radius.clear();
  EXPECT_THROW(render::render_preview(bare, nullptr, s), RuntimeError);
}
