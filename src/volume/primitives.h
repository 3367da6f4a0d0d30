// Analytic level sets: the exact signed distance of a shape, written into a narrow band.
#pragma once

#include <functional>
#include <string>

#include "volume/level_set.h"

namespace scatree::volume {

// Voxelizes `distance` (a signed distance, or a 1-Lipschitz lower bound of one: negative inside)
// over `bounds` grown by the band. Threaded; the result does not depend on the thread count.
LevelSet level_set_from_distance(const std::function<double(const Vec3d&)>& distance, const Bounds& bounds,
                                 const GridSpec& spec, const std::string& what);

// Shapes, Y up. Sizes in world units.
LevelSet make_sphere(const Vec3d& center, double radius, const GridSpec& spec);
LevelSet make_box(const Vec3d& center, const Vec3d& size, const GridSpec& spec);
// A solid cone standing on its base disc (centre `base`), apex `height` above it.
LevelSet make_cone(const Vec3d& base, double radius, double height, const GridSpec& spec);
// A ring around the Y axis: `major_radius` to the tube's centre, tube radius `minor_radius`.
LevelSet make_torus(const Vec3d& center, double major_radius, double minor_radius, const GridSpec& spec);

// The exact signed distances the makers use (for tests, and for anyone needing the shapes).
double sphere_distance(const Vec3d& p, const Vec3d& center, double radius);
double box_distance(const Vec3d& p, const Vec3d& center, const Vec3d& size);
double cone_distance(const Vec3d& p, const Vec3d& base, double radius, double height);
double torus_distance(const Vec3d& p, const Vec3d& center, double major_radius, double minor_radius);

}  // namespace scatree::volume
