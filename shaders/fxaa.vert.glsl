#version 450
// FXAA pass vertex stage: one triangle that covers the whole viewport (no vertex buffer): vertices
// 0, 1, 2 at clip (-1,-1), (3,-1), (-1,3); the scissor / render area cut it to the pass's area. Depth 0.5:
// between the gate's marks (0 edge, 1 none), tested by the filter draw.
void main() {
  vec2 corner = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
  gl_Position = vec4(corner * 2.0 - 1.0, 0.5, 1.0);
}
