// Level-set operations: CSG, smoothing filters, morphology, transforms.
#pragma once

#include <vector>

#include "volume/level_set.h"

namespace scatree::volume {

enum class CsgOperation { kUnion, kIntersect, kSubtract };

// Folds the inputs left to right (a - b - c for subtract). Inputs of other voxel sizes are
// resampled to the first one's grid.
LevelSet combine(const std::vector<LevelSet>& inputs, CsgOperation operation);

enum class SmoothFilter { kMean, kGaussian, kMedian, kMeanCurvature };

// `width` is the filter's radius in voxels (ignored by mean curvature).
LevelSet smooth(const LevelSet& input, SmoothFilter filter, int width, int iterations);

enum class ReshapeOperation { kDilate, kErode, kOffset, kOpen, kClose };

// Moves the surface by `distance` world units: dilate grows, erode shrinks, offset grows for a
// positive and shrinks for a negative distance, open erodes then dilates, close the reverse.
// Refuses (RuntimeError) when the grown bounding box would exceed `max_voxels`.
LevelSet reshape(const LevelSet& input, ReshapeOperation operation, double distance,
                 std::uint64_t max_voxels = 2'000'000'000ULL);

// Applies an affine transform (row vectors, p' = p * m). The result is resampled onto an
// axis-aligned grid whose voxel size scales with the transform's mean scale, and rebuilt as a
// proper distance field (a non-uniform scale does not keep distances).
LevelSet transform_level_set(const LevelSet& input, const Mat44d& matrix);

}  // namespace scatree::volume
