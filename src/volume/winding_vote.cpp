// The translation unit that includes Embree.
#include "volume/winding_vote.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <memory>

#include "core/error.h"
#include "core/interrupt.h"

namespace scatree::volume {
namespace {

struct Crossing {
  float t;
  std::uint32_t triangle;
};

// rtcIntersect1 with a filter that records every hit and rejects it, so traversal goes on.
struct CollectingContext {
  RTCIntersectContext context;
  std::vector<Crossing>* crossings;
};

void collect(const RTCFilterFunctionNArguments* args) {
  auto* collecting = reinterpret_cast<CollectingContext*>(args->context);
  const RTCRay* ray = reinterpret_cast<const RTCRay*>(args->ray);
  const RTCHit* hit = reinterpret_cast<const RTCHit*>(args->hit);
  collecting->crossings->push_back({ray->tfar, hit->primID});
  args->valid[0] = 0;
}

struct Scene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Scene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

std::unique_ptr<Scene> build_scene(const io::Mesh& mesh) {
  auto s = std::make_unique<Scene>();
  s->device = rtcNewDevice(nullptr);
  if (!s->device) throw RuntimeError("Embree could not start");
  s->scene = rtcNewScene(s->device);
  rtcSetSceneFlags(s->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geometry = rtcNewGeometry(s->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.positions.size()));
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    vertices[3 * i] = mesh.positions[i].x;
    vertices[3 * i + 1] = mesh.positions[i].y;
    vertices[3 * i + 2] = mesh.positions[i].z;
  }
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.triangles.size()));
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) indices[3 * f + c] = mesh.triangles[f][c];
  }
  rtcSetGeometryIntersectFilterFunction(geometry, collect);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(s->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(s->scene);
  return s;
}

}  // namespace

InsideVotes vote_inside(const io::Mesh& mesh, double voxel_size, const VoxelBox& box) {
  InsideVotes result;
  result.box = box;
  result.votes.assign(box.count(), 0);
  const auto scene = build_scene(mesh);

  // The sign each triangle gives a crossing along each axis: +1 entering (against its outward
  // normal), -1 leaving; 0 for a triangle seen edge-on.
  std::vector<std::array<std::int8_t, 3>> sense(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    const Vec3d n = (b - a) % (c - a);
    for (int axis = 0; axis < 3; ++axis) sense[f][axis] = n[axis] < 0 ? 1 : (n[axis] > 0 ? -1 : 0);
  }

  // Every vote is about the same point, a hair off the voxel centre, so that rows rarely graze a
  // mesh edge exactly and the six votes of a closed mesh always agree.
  constexpr double kOffset[3] = {0.0137, 0.0291, 0.0071};
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const std::int64_t length = box.size[axis];
    tbb::parallel_for(
        tbb::blocked_range2d<std::int64_t>(0, box.size[v], 0, box.size[u]),
        [&](const tbb::blocked_range2d<std::int64_t>& range) {
          throw_if_interrupted();
          std::vector<Crossing> crossings;
          CollectingContext collecting;
          for (std::int64_t rv = range.rows().begin(); rv != range.rows().end(); ++rv) {
            for (std::int64_t ru = range.cols().begin(); ru != range.cols().end(); ++ru) {
              std::array<std::int64_t, 3> ijk{};
              ijk[u] = box.origin[u] + ru;
              ijk[v] = box.origin[v] + rv;
              const double start = (box.origin[axis] - 1) * voxel_size;
              RTCRayHit ray;
              float origin[3];
              origin[axis] = static_cast<float>(start);
              origin[u] = static_cast<float>((ijk[u] + kOffset[u]) * voxel_size);
              origin[v] = static_cast<float>((ijk[v] + kOffset[v]) * voxel_size);
              ray.ray.org_x = origin[0];
              ray.ray.org_y = origin[1];
              ray.ray.org_z = origin[2];
              ray.ray.dir_x = axis == 0 ? 1.0f : 0.0f;
              ray.ray.dir_y = axis == 1 ? 1.0f : 0.0f;
              ray.ray.dir_z = axis == 2 ? 1.0f : 0.0f;
              ray.ray.tnear = 0.0f;
              ray.ray.tfar = static_cast<float>((length + 2) * voxel_size);
              ray.ray.mask = 0xFFFFFFFFu;
              ray.ray.flags = 0;
              ray.ray.time = 0.0f;
              ray.hit.geomID = RTC_INVALID_GEOMETRY_ID;
              ray.hit.primID = RTC_INVALID_GEOMETRY_ID;
              crossings.clear();
              rtcInitIntersectContext(&collecting.context);
              collecting.crossings = &crossings;
              rtcIntersect1(scene->scene, &collecting.context, &ray);
              if (crossings.empty()) continue;
              std::sort(crossings.begin(), crossings.end(), [](const Crossing& a, const Crossing& b) {
                return a.t != b.t ? a.t < b.t : a.triangle < b.triangle;
              });
              crossings.erase(std::unique(crossings.begin(), crossings.end(),
                                          [](const Crossing& a, const Crossing& b) { return a.triangle == b.triangle; }),
                              crossings.end());
              int total = 0;
              for (const Crossing& c : crossings) total += sense[c.triangle][axis];
              int forward = 0;
              std::size_t next = 0;
              for (std::int64_t r = 0; r < length; ++r) {
                const double t = (box.origin[axis] + r + kOffset[axis]) * voxel_size - start;
                while (next < crossings.size() && crossings[next].t < t) forward += sense[crossings[next++].triangle][axis];
                ijk[axis] = box.origin[axis] + r;
                const int backward = forward - total;
                result.votes[box.index(ijk[0], ijk[1], ijk[2])] +=
                    static_cast<std::uint8_t>((forward != 0) + (backward != 0));
              }
            }
          }
        });
  }
  throw_if_interrupted();
  return result;
}

std::uint64_t count_ambiguous(const InsideVotes& votes) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, votes.votes.size()), std::uint64_t(0),
      [&](const tbb::blocked_range<std::size_t>& r, std::uint64_t n) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) n += InsideVotes::disputed(votes.votes[i]);
        return n;
      },
      std::plus<std::uint64_t>());
}

}  // namespace scatree::volume
