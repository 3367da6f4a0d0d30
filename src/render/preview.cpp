#include "render/preview.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/random.h"

namespace scatree::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Device {
  RTCDevice device = rtcNewDevice("threads=0");
  RTCScene scene = nullptr;
  ~Device() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

}  // namespace

void skeleton_bounds(const skeleton::Skeleton& s, const io::Mesh* leaves, Vec3d& centre, double& radius) {
  Vec3d lo(1e300), hi(-1e300);
  auto grow = [&](const Vec3d& p, double r) {
    lo = Vec3d(std::min(lo.x, p.x - r), std::min(lo.y, p.y - r), std::min(lo.z, p.z - r));
    hi = Vec3d(std::max(hi.x, p.x + r), std::max(hi.y, p.y + r), std::max(hi.z, p.z + r));
  };
  for (std::size_t i = 0; i < s.size(); ++i) grow(s.positions[i], s.radius.empty() ? 0.0 : s.radius[i]);
  if (leaves) {
    for (const Vec3f& p : leaves->positions) grow(Vec3d(p), 0.0);
  }
  if (lo.x > hi.x) throw RuntimeError("nothing to frame: the skeleton is empty");
  centre = (lo + hi) * 0.5;
  radius = std::max((hi - lo).length() * 0.5, 1e-6);
}

Image render_preview(const skeleton::Skeleton& s, const io::Mesh* leaves, const PreviewSettings& settings) {
  if (s.size() == 0) throw RuntimeError("the skeleton has no nodes");
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!(s.radius.size() == s.size() && s.radius[i] > 0)) {
      throw RuntimeError("skeleton node " + std::to_string(i) + " has no radius above 0 (run pipe_radii first)");
    }
  }
  Device d;
  if (!d.device) throw RuntimeError("Embree could not start a device");
  d.scene = rtcNewScene(d.device);
  rtcSetSceneBuildQuality(d.scene, RTC_BUILD_QUALITY_MEDIUM);

  // One curve per segment, two control points each: (parent, radius) and (node, radius).
  std::size_t segments = 0;
  for (std::int32_t p : s.parent) segments += p >= 0;
  RTCGeometry curves = rtcNewGeometry(d.device, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
  auto* vertex = static_cast<float*>(rtcSetNewGeometryBuffer(curves, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float),
                                                             std::max<std::size_t>(2, 2 * segments)));
  auto* index = static_cast<unsigned*>(rtcSetNewGeometryBuffer(curves, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, sizeof(unsigned),
                                                               std::max<std::size_t>(1, segments)));
  std::size_t k = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.parent[i] < 0) continue;
    const auto p = static_cast<std::size_t>(s.parent[i]);
    const Vec3d& a = s.positions[p];
    const Vec3d& b = s.positions[i];
    float* v = vertex + 8 * k;
    v[0] = static_cast<float>(a.x), v[1] = static_cast<float>(a.y), v[2] = static_cast<float>(a.z), v[3] = s.radius[p];
    v[4] = static_cast<float>(b.x), v[5] = static_cast<float>(b.y), v[6] = static_cast<float>(b.z), v[7] = s.radius[i];
    index[k] = static_cast<unsigned>(2 * k);
    ++k;
  }
  if (segments == 0) {  // a lone root: a ball
    for (int c = 0; c < 8; c += 4) {
      vertex[c] = static_cast<float>(s.positions[0].x), vertex[c + 1] = static_cast<float>(s.positions[0].y);
      vertex[c + 2] = static_cast<float>(s.positions[0].z), vertex[c + 3] = s.radius[0];
    }
    index[0] = 0;
  }
  rtcCommitGeometry(curves);
  const unsigned bark_id = rtcAttachGeometry(d.scene, curves);
  rtcReleaseGeometry(curves);
  unsigned leaf_id = RTC_INVALID_GEOMETRY_ID;
  if (leaves && !leaves->triangles.empty()) {
    RTCGeometry mesh = rtcNewGeometry(d.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(mesh, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, leaves->positions.data(), 0, sizeof(Vec3f),
                               leaves->positions.size());
    rtcSetSharedGeometryBuffer(mesh, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, leaves->triangles.data(), 0, 3 * sizeof(std::uint32_t),
                               leaves->triangles.size());
    rtcCommitGeometry(mesh);
    leaf_id = rtcAttachGeometry(d.scene, mesh);
    rtcReleaseGeometry(mesh);
  }
  rtcCommitScene(d.scene);
  throw_if_interrupted();

  Vec3d centre;
  double radius;
  skeleton_bounds(s, leaves, centre, radius);
  const double ao_distance = settings.ao_distance > 0 ? settings.ao_distance : 0.1 * radius;
  const Camera& cam = settings.camera;
  const Vec3d forward = (cam.look_at - cam.position).normalized();
  const Vec3d right = (forward % Vec3d(0, 1, 0)).normalized();
  const Vec3d up = right % forward;
  const double tx = std::tan(cam.horizontal_fov * kPi / 360.0), ty = tx * settings.height / settings.width;
  const Vec3d sun = Vec3d(0.6, 1.0, 0.5).normalized();
  const Vec3d bark_colour(0.33, 0.25, 0.18);

  Image image(settings.width, settings.height);
  tbb::parallel_for(tbb::blocked_range<int>(0, settings.height, 4), [&](const tbb::blocked_range<int>& rows) {
    RTCIntersectContext context;
    for (int y = rows.begin(); y != rows.end(); ++y) {
      for (int x = 0; x < settings.width; ++x) {
        if (interrupted()) return;  // a huge image stops within a pixel of Ctrl-C
        const double u = (2.0 * (x + 0.5) / settings.width - 1.0) * tx, v = (1.0 - 2.0 * (y + 0.5) / settings.height) * ty;
        const Vec3d dir = (forward + right * u + up * v).normalized();
        RTCRayHit hit{};
        hit.ray.org_x = static_cast<float>(cam.position.x), hit.ray.org_y = static_cast<float>(cam.position.y);
        hit.ray.org_z = static_cast<float>(cam.position.z);
        hit.ray.dir_x = static_cast<float>(dir.x), hit.ray.dir_y = static_cast<float>(dir.y), hit.ray.dir_z = static_cast<float>(dir.z);
        hit.ray.tnear = 0.0f;
        hit.ray.tfar = std::numeric_limits<float>::infinity();
        hit.ray.mask = 0xFFFFFFFFu;
        hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcInitIntersectContext(&context);
        rtcIntersect1(d.scene, &context, &hit);
        float* out = image.at(x, y);
        if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        Vec3d n = Vec3d(hit.hit.Ng_x, hit.hit.Ng_y, hit.hit.Ng_z);
        if (n.length() == 0) n = -dir;
        n.normalize();
        if ((n ^ dir) > 0) n = -n;  // leaves are double-sided
        Vec3d albedo = bark_colour;
        if (hit.hit.geomID == leaf_id && !leaves->colors.empty()) albedo = Vec3d(leaves->colors[leaves->triangles[hit.hit.primID][0]]);
        (void)bark_id;
        const Vec3d p = cam.position + dir * static_cast<double>(hit.ray.tfar) + n * (1e-4 * radius);
        // Sun: one shadow ray.
        RTCRay shadow{};
        shadow.org_x = static_cast<float>(p.x), shadow.org_y = static_cast<float>(p.y), shadow.org_z = static_cast<float>(p.z);
        shadow.dir_x = static_cast<float>(sun.x), shadow.dir_y = static_cast<float>(sun.y), shadow.dir_z = static_cast<float>(sun.z);
        shadow.tnear = 0.0f, shadow.tfar = std::numeric_limits<float>::infinity(), shadow.mask = 0xFFFFFFFFu;
        rtcInitIntersectContext(&context);
        rtcOccluded1(d.scene, &context, &shadow);
        const double lit = shadow.tfar < 0 ? 0.0 : std::max(0.0, n ^ sun);
        // Sky: cosine-weighted occlusion rays, from a stream per pixel.
        RandomStream random = RandomStream::substream(settings.seed, static_cast<std::uint64_t>(y) * settings.width + x);
        const Vec3d t = (std::fabs(n.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0)) % n;
        const Vec3d tn = t.normalized(), bn = n % tn;
        int open = 0;
        for (int a = 0; a < settings.ao_samples; ++a) {
          const double r1 = random.uniform(), r2 = random.uniform();
          const double sr = std::sqrt(r1), phi = 2 * kPi * r2;
          const Vec3d w = tn * (sr * std::cos(phi)) + bn * (sr * std::sin(phi)) + n * std::sqrt(1 - r1);
          RTCRay ao{};
          ao.org_x = shadow.org_x, ao.org_y = shadow.org_y, ao.org_z = shadow.org_z;
          ao.dir_x = static_cast<float>(w.x), ao.dir_y = static_cast<float>(w.y), ao.dir_z = static_cast<float>(w.z);
          ao.tnear = 0.0f, ao.tfar = static_cast<float>(ao_distance), ao.mask = 0xFFFFFFFFu;
          rtcInitIntersectContext(&context);
          rtcOccluded1(d.scene, &context, &ao);
          open += ao.tfar >= 0;
        }
        const double sky = settings.ao_samples > 0 ? static_cast<double>(open) / settings.ao_samples : 1.0;
        const Vec3d colour = albedo * (1.1 * lit + 0.45 * sky * (0.6 + 0.4 * n.y));
        out[0] = static_cast<float>(colour.x), out[1] = static_cast<float>(colour.y), out[2] = static_cast<float>(colour.z), out[3] = 1.0f;
      }
    }
  });
  throw_if_interrupted();
  return image;
}

}  // namespace scatree::render
