#version 450
// Vertex normals: gather the area-weighted normals of the faces around each vertex through the CSR
// vertex->face list and normalise. A gather, so no float atomics are needed. One invocation per vertex.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(local_size_x = DH_NORMALS_WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = DH_BIND_FACE_NORMALS) readonly buffer FaceNormals { float face_normals[]; };
layout(std430, set = 0, binding = DH_BIND_ADJ_OFFSETS) readonly buffer AdjOffsets { uint adj_offsets[]; };
layout(std430, set = 0, binding = DH_BIND_ADJ_FACES) readonly buffer AdjFaces { uint adj_faces[]; };
layout(std430, set = 0, binding = DH_BIND_NORMALS) writeonly buffer Normals { float normals[]; };
layout(push_constant) uniform Push { NormalsPush pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.vertex_count) return;
  vec3 n = vec3(0.0);
  for (uint i = adj_offsets[v]; i < adj_offsets[v + 1u]; ++i) {
    uint f = adj_faces[i];
    n += vec3(face_normals[3u * f], face_normals[3u * f + 1u], face_normals[3u * f + 2u]);
  }
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);  // isolated vertex: any unit vector, never NaN
  normals[3u * v] = n.x;
  normals[3u * v + 1u] = n.y;
  normals[3u * v + 2u] = n.z;
}
