#include "volume/operations.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/LevelSetFilter.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/text.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {
namespace {

openvdb::FloatGrid::Ptr resampled_to(const openvdb::FloatGrid& input, const openvdb::math::Transform& target,
                                     float background) {
  auto output = openvdb::FloatGrid::create(background);
  output->setTransform(target.copy());
  output->setGridClass(openvdb::GRID_LEVEL_SET);
  InterruptCheck check;
  openvdb::tools::resampleToMatch<openvdb::tools::BoxSampler>(input, *output, check);
  throw_if_interrupted();
  return output;
}

}  // namespace

LevelSet combine(const std::vector<LevelSet>& inputs, CsgOperation operation) {
  if (inputs.empty()) throw RuntimeError("nothing to combine");
  ensure_openvdb();
  openvdb::FloatGrid::Ptr result = grid_of(inputs.front())->deepCopy();
  for (std::size_t i = 1; i < inputs.size(); ++i) {
    throw_if_interrupted();
    openvdb::FloatGrid::ConstPtr other = grid_of(inputs[i]);
    if (other->transform() != result->transform()) other = resampled_to(*other, result->transform(), result->background());
    switch (operation) {
      case CsgOperation::kUnion: result = openvdb::tools::csgUnionCopy(*result, *other); break;
      case CsgOperation::kIntersect: result = openvdb::tools::csgIntersectionCopy(*result, *other); break;
      case CsgOperation::kSubtract: result = openvdb::tools::csgDifferenceCopy(*result, *other); break;
    }
  }
  return wrap(result);
}

LevelSet smooth(const LevelSet& input, SmoothFilter filter, int width, int iterations) {
  ensure_openvdb();
  auto grid = grid_of(input)->deepCopy();
  InterruptCheck check;
  openvdb::tools::LevelSetFilter<openvdb::FloatGrid, openvdb::FloatGrid, InterruptCheck> filterer(*grid, &check);
  for (int i = 0; i < iterations; ++i) {
    switch (filter) {
      case SmoothFilter::kMean: filterer.mean(width); break;
      case SmoothFilter::kGaussian: filterer.gaussian(width); break;
      case SmoothFilter::kMedian: filterer.median(width); break;
      case SmoothFilter::kMeanCurvature: filterer.meanCurvature(); break;
    }
    throw_if_interrupted();
  }
  return wrap(grid);
}

LevelSet reshape(const LevelSet& input, ReshapeOperation operation, double distance, std::uint64_t max_voxels) {
  ensure_openvdb();
  // Every operation passes through the surface moved out by |distance| (dilate, offset, open and
  // close grow first or at all), so the budget is checked on the bounds grown by that much.
  if (const Bounds b = input.bounds(); b.valid) {
    const double grow = 2.0 * (std::fabs(distance) + input.half_width());
    const double h = input.voxel_size();
    check_voxel_budget((b.max.x - b.min.x + grow) / h, (b.max.y - b.min.y + grow) / h, (b.max.z - b.min.z + grow) / h,
                       max_voxels, "reshaping by " + format_number(distance));
  }
  auto grid = grid_of(input)->deepCopy();
  InterruptCheck check;
  openvdb::tools::LevelSetFilter<openvdb::FloatGrid, openvdb::FloatGrid, InterruptCheck> filterer(*grid, &check);
  // OpenVDB's offset adds to the distance: a positive offset shrinks the shape.
  const float d = static_cast<float>(std::fabs(distance));
  switch (operation) {
    case ReshapeOperation::kDilate: filterer.offset(-d); break;
    case ReshapeOperation::kErode: filterer.offset(d); break;
    case ReshapeOperation::kOffset: filterer.offset(static_cast<float>(-distance)); break;
    case ReshapeOperation::kOpen: filterer.offset(d); filterer.offset(-d); break;
    case ReshapeOperation::kClose: filterer.offset(-d); filterer.offset(d); break;
  }
  throw_if_interrupted();
  return wrap(grid);
}

LevelSet transform_level_set(const LevelSet& input, const Mat44d& m) {
  ensure_openvdb();
  const auto source = grid_of(input);
  openvdb::math::Mat4d matrix;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) matrix(r, c) = m[r][c];
  const double scale = std::cbrt(std::fabs(m.determinant()));
  if (!(scale > 0.0)) throw RuntimeError("the transform flattens the level set (zero scale)");
  // Where the active voxels go, within the reach of the result's grid (resampling far out wraps
  // its coordinates, or runs for ever).
  if (const Bounds b = input.bounds(); b.valid) {
    Vec3d lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d p((corner & 1) ? b.max.x : b.min.x, (corner & 2) ? b.max.y : b.min.y, (corner & 4) ? b.max.z : b.min.z);
      const Vec3d q = p * m;  // row vectors, as the matrix is applied below
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
    }
    check_voxel_reach(lo, hi, 2 * source->background() * scale, source->voxelSize()[0] * scale, "the transformed level set");
  }
  auto moved = source->deepCopy();
  openvdb::math::Transform::Ptr xform = source->transform().copy();
  xform->postMult(matrix);
  moved->setTransform(xform);
  const auto target = openvdb::math::Transform::createLinearTransform(source->voxelSize()[0] * scale);
  auto result = resampled_to(*moved, *target, static_cast<float>(source->background() * scale));
  return wrap(result);
}

}  // namespace scatree::volume
