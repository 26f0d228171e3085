// Embree 3 ray casting (see ray_caster.h).
#include "dense/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "common/error.h"

namespace dh {

RayCaster::RayCaster(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  // Embree takes the indices on trust (an index past the vertices reads out of bounds when the BVH is
  // built), so they are checked here.
  const Eigen::Index V = positions.rows();
  if (triangles.rows() == 0) throw Error("ray casting: the mesh has no triangles");
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (triangles(f, c) < 0 || triangles(f, c) >= V)
        throw Error("ray casting: triangle " + std::to_string(f) + " refers to vertex " +
                    std::to_string(triangles(f, c)) + " but the mesh has " + std::to_string(V) + " vertices");
  // One thread for the build keeps the BVH (and so hit order on ties) the same from run to run; builds
  // are parallel across scans instead.
  device_ = rtcNewDevice("threads=1");
  if (!device_) throw Error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  scene_ = rtcNewScene(device_);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), positions.rows()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), triangles.rows()));
  if (!vb || !ib) {  // the destructor does not run for a constructor that throws
    rtcReleaseGeometry(geom);
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw Error("Embree: cannot allocate geometry buffers");
  }
  std::memcpy(vb, positions.data(), sizeof(float) * 3 * positions.rows());
  for (Eigen::Index i = 0; i < triangles.size(); ++i) ib[i] = static_cast<unsigned>(triangles.data()[i]);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
}

RayCaster::~RayCaster() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

float RayCaster::intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float max_t, int* triangle) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = max_t;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<float>::infinity();
  if (triangle) *triangle = static_cast<int>(rh.hit.primID);
  return rh.ray.tfar;
}

float RayCaster::nearest_crossing(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float max_t, int* triangle) const {
  // Each way from a little behind the origin, so that an origin on the surface itself crosses it (t = 0).
  const float back = 1e-4f * std::max(1.0f, max_t);
  int forward = -1, backward = -1;
  const float tp = intersect(o - back * d, d, max_t + back, &forward) - back;
  const float tn = intersect(o + back * d, -d, max_t + back, &backward) - back;
  if (!std::isfinite(tp) && !std::isfinite(tn)) return std::numeric_limits<float>::quiet_NaN();
  if (triangle) *triangle = tp <= tn ? forward : backward;
  return tp <= tn ? tp : -tn;
}

}  // namespace dh
