// The face pass's fragment stage, included by face.frag.glsl (colour, normal and distance outputs: EXR)
// and face_color.frag.glsl (colour only: PNG, preview, swapchain), so that a pipeline declares exactly the
// outputs its target keeps.
//
// Skin-like shading in camera space: wrapped diffuse (light bleeding past the terminator, warmer there, a
// cheap stand-in for subsurface scattering) plus a soft, low Blinn-Phong specular, from a key and a fill
// light. Writes linear radiance, the camera-space normal and the camera distance.

layout(location = 0) in vec3 v_camera_position;
layout(location = 1) in vec3 v_camera_normal;
layout(location = 2) in vec2 v_uv;
layout(location = 3) in float v_difference_mm;
layout(location = 4) in vec4 v_albedo;  // a head part's albedo (mouth, teeth, eyes), or w = 1: the skin

layout(std140, set = 0, binding = DH_BIND_FRAME) uniform Frame { FrameUniforms frame; };
layout(set = 0, binding = DH_BIND_TEXTURE) uniform sampler2D albedo_map;

layout(location = DH_OUT_COLOR) out vec4 out_color;
#ifdef DH_FACE_DATA_CHANNELS
layout(location = DH_OUT_NORMAL) out vec4 out_normal;
layout(location = DH_OUT_DISTANCE) out float out_distance;
#endif

vec3 light(vec3 n, vec3 view, vec4 l, vec3 albedo) {
  vec3 dir = normalize(l.xyz);
  float ndl = dot(n, dir);
  float wrap = frame.shading.w;
  float wrapped = max((ndl + wrap) / (1.0 + wrap), 0.0);
  float direct = max(ndl, 0.0);
  // The part of the wrapped term beyond the plain Lambert one is tinted red (light scattered in skin).
  vec3 diffuse = albedo * (direct + (wrapped - direct) * vec3(1.0, 0.45, 0.3));
  vec3 h = normalize(dir + view);
  float spec = frame.shading.y * pow(max(dot(n, h), 0.0), frame.shading.z) * step(0.0, ndl);
  return l.w * (diffuse + vec3(spec));
}

// Heat map colour of t in [0, 1]: blue (no difference) → cyan → green → yellow → red (full scale), linear.
vec3 heat_color(float t) {
  t = clamp(t, 0.0, 1.0);
  vec3 c = clamp(vec3(1.5 - abs(4.0 * t - 3.0), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 1.0)), 0.0, 1.0);
  return c * c;  // the ramp is drawn in sRGB-like steps; squared ≈ linear
}

const vec3 kPlainSkin = vec3(0.55, 0.36, 0.28);  // linear albedo of the untextured face

void main() {
  vec3 n = normalize(v_camera_normal);
  if (!gl_FrontFacing) n = -n;  // open mesh: the inside of the lips / mouth is seen from the back
  vec3 view = normalize(-v_camera_position);
  vec3 skin = mix(kPlainSkin, texture(albedo_map, v_uv).rgb, frame.surface.x);
  vec3 albedo = v_albedo.w > 0.5 ? skin : v_albedo.rgb;
  if (frame.surface.y > 0.0) albedo = heat_color(v_difference_mm / frame.surface.z);
  vec3 radiance = albedo * frame.shading.x + light(n, view, frame.key_light, albedo) +
                  light(n, view, frame.fill_light, albedo);
  out_color = vec4(radiance, 1.0);
#ifdef DH_FACE_DATA_CHANNELS
  out_normal = vec4(n, 1.0);
  out_distance = length(v_camera_position);
#endif
}
