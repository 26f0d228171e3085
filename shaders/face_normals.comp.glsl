#version 450
// Area-weighted face normals of the blended mesh: n_f = (p1 - p0) × (p2 - p0), |n_f| = 2·area, so summing
// them around a vertex weights each face by its area. One invocation per triangle.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(local_size_x = DH_NORMALS_WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = DH_BIND_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, set = 0, binding = DH_BIND_TRIANGLES) readonly buffer Triangles { uint triangles[]; };
layout(std430, set = 0, binding = DH_BIND_FACE_NORMALS) writeonly buffer FaceNormals { float face_normals[]; };
layout(push_constant) uniform Push { NormalsPush pc; };

vec3 position(uint i) { return vec3(positions[3u * i], positions[3u * i + 1u], positions[3u * i + 2u]); }

void main() {
  uint f = gl_GlobalInvocationID.x;
  if (f >= pc.triangle_count) return;
  vec3 p0 = position(triangles[3u * f]);
  vec3 p1 = position(triangles[3u * f + 1u]);
  vec3 p2 = position(triangles[3u * f + 2u]);
  vec3 n = cross(p1 - p0, p2 - p0);
  face_normals[3u * f] = n.x;
  face_normals[3u * f + 1u] = n.y;
  face_normals[3u * f + 2u] = n.z;
}
