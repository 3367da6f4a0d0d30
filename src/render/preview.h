// A fast preview: the skeleton ray-traced directly with Embree (round linear curves with each
// node's radius, leaves as their triangles), shaded by a sun, a sky and ambient occlusion.
#pragma once

#include "io/mesh.h"
#include "render/image.h"
#include "render/povray.h"
#include "skeleton/skeleton.h"

namespace scatree::render {

struct PreviewSettings {
  int width = 512, height = 512;
  Camera camera;
  int ao_samples = 4;        // occlusion rays per pixel
  double ao_distance = 0.0;  // world units; 0: a tenth of the scene's radius
  std::uint64_t seed = 0;
};

// Throws RuntimeError for a skeleton without radii (run pipe_radii first).
Image render_preview(const skeleton::Skeleton& skeleton, const io::Mesh* leaves, const PreviewSettings& settings);

// Bounding sphere of the skeleton's nodes (grown by their radii) and the leaves.
void skeleton_bounds(const skeleton::Skeleton& skeleton, const io::Mesh* leaves, Vec3d& centre, double& radius);

}  // namespace scatree::render
