#include "core/math.h"

namespace scatree {

Mat44d compose_transform(const Vec3d& translate, const Vec3d& rotate_degrees, const Vec3d& scale,
                         const Vec3d& pivot) {
  Mat44d to_pivot, scaling, rx, ry, rz, from_pivot, translation;
  to_pivot.setTranslation(-pivot);
  scaling.setScale(scale);
  rx.setAxisAngle(Vec3d(1, 0, 0), radians(rotate_degrees.x));
  ry.setAxisAngle(Vec3d(0, 1, 0), radians(rotate_degrees.y));
  rz.setAxisAngle(Vec3d(0, 0, 1), radians(rotate_degrees.z));
  from_pivot.setTranslation(pivot);
  translation.setTranslation(translate);
  return to_pivot * scaling * rx * ry * rz * from_pivot * translation;
}

}  // namespace scatree
