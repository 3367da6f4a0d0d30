// The bark catalogue: every look parses and renders through POV-Ray, and no two look alike.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "render/image.h"
#include "render/povray.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;

namespace {

// A trunk-like cylinder with UVs: u around, v along, in world units (0.6 radius, 2 high).
io::Mesh cylinder() {
  io::Mesh m;
  constexpr int kAround = 32, kAlong = 12;
  for (int j = 0; j <= kAlong; ++j) {
    for (int i = 0; i <= kAround; ++i) {
      const double a = 2 * kPi * i / kAround;
      m.positions.emplace_back(static_cast<float>(0.6 * std::cos(a)), static_cast<float>(2.0 * j / kAlong), static_cast<float>(0.6 * std::sin(a)));
      m.uvs.emplace_back(static_cast<float>(0.6 * a / 0.5), static_cast<float>(2.0 * j / kAlong / 0.5));
    }
  }
  for (int j = 0; j < kAlong; ++j) {
    for (int i = 0; i < kAround; ++i) {
      const auto v = static_cast<std::uint32_t>(j * (kAround + 1) + i), up = v + kAround + 1;
      m.triangles.push_back({v, up, v + 1});
      m.triangles.push_back({v + 1, up, up + 1});
    }
  }
  return m;
}

}  // namespace

TEST(Barks, FifteenLooksEachRendersAndNoTwoLookAlike) {
  const auto& names = render::bark_style_names();
  EXPECT_EQ(names.size(), 15u);  // the seed thesis's catalogue
  const fs::path dir = fs::temp_directory_path() / ("scatree-barks-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const io::Mesh bark = cylinder();
  std::map<std::string, render::Image> images;
  for (const std::string& name : names) {
    const std::string include = name + ".inc";
    render::write_geometry_include(dir / include, bark, render::LeafGeometry{}, name, 0.05);
    render::FrameScene scene;
    scene.include_name = include;
    scene.width = 48, scene.height = 64;
    render::bounding_sphere({&bark}, scene.centre, scene.radius);
    scene.ground = false;
    render::Orbit orbit;
    orbit.elevation = 10;
    scene.camera = render::orbit_camera(orbit, scene.centre, scene.radius, 1, 1, 1, scene.width, scene.height);
    const fs::path pov = dir / (name + ".pov"), exr = dir / (name + ".exr");
    render::write_frame_scene(pov, scene);
    ASSERT_NO_THROW(render::run_povray(pov, exr, scene, {})) << name;
    images.emplace(name, render::read_exr(exr));
  }
  // Where both images show bark: the mean luminance difference, against the pair's mean luminance.
  auto luminance = [](const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; };
  for (auto a = images.begin(); a != images.end(); ++a) {
    for (auto b = std::next(a); b != images.end(); ++b) {
      double diff = 0, sum = 0;
      int pixels = 0;
      for (int y = 0; y < a->second.height; ++y) {
        for (int x = 0; x < a->second.width; ++x) {
          const float* p = a->second.at(x, y);
          const float* q = b->second.at(x, y);
          if (p[3] < 0.99f || q[3] < 0.99f) continue;
          diff += std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]);
          sum += luminance(p) + luminance(q);
          ++pixels;
        }
      }
      ASSERT_GT(pixels, 500) << a->first << " and " << b->first << " show too little bark";
      EXPECT_GT(diff / sum, 0.08) << a->first << " and " << b->first << " look alike";
    }
  }
  fs::remove_all(dir);
}
