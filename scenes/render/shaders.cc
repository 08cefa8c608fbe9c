// GLSL programs of the offscreen renderer (see shaders.h).
#include "scenes/render/shaders.h"

#include <GL/glext.h>

#include <cstdio>
#include <stdexcept>
#include <string>

namespace wiser::scenes::render {
namespace {

// Intensities. A white surface facing up comes out at about 0.9 (not
// clipped), and the lit faces of a coloured cube stay saturated.
constexpr float kAmbient = 0.3f;
constexpr float kKeyDiffuse = 0.5f;
constexpr float kFillDiffuse = 0.3f;
constexpr float kSpecular = 0.12f;
// Blinn-Phong exponent 2^kShininessSquarings = 32, evaluated by repeated
// squaring: llvmpipe's pow() (exp2 of log2) cost as much as the rest of the
// shader.
constexpr int kShininessSquarings = 5;
// Textured planes are printed cards: mostly ambient, so the picture stays
// legible in any light, with enough key light left to show shadows on them.
constexpr float kTextureAmbient = 0.72f;
constexpr float kTextureKeyDiffuse = 0.2f;
constexpr float kTextureFillDiffuse = 0.15f;

constexpr const char* kLitVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_model0;
layout(location = 4) in vec4 a_model1;
layout(location = 5) in vec4 a_model2;
layout(location = 6) in vec3 a_normal0;
layout(location = 7) in vec3 a_normal1;
layout(location = 8) in vec3 a_normal2;
layout(location = 9) in vec3 a_colour;
layout(location = 10) in uint a_segment;

uniform mat4 u_view_projection;
out vec3 v_normal;  // world
out vec2 v_uv;
flat out vec3 v_colour;
flat out uint v_segment;
#ifdef SHADOWS
uniform mat4 u_light_matrix;
uniform float u_normal_offset;
out vec3 v_shadow;  // shadow-map coordinates and depth
#endif

void main() {
  vec4 p = vec4(a_position, 1.0);
  vec3 world = vec3(dot(a_model0, p), dot(a_model1, p), dot(a_model2, p));
  vec3 normal = normalize(mat3(a_normal0, a_normal1, a_normal2) * a_normal);
  v_normal = normal;
  v_uv = a_uv;
  v_colour = a_colour;
  v_segment = a_segment;
#ifdef SHADOWS
  // Looked up from a point pushed off the surface along its normal, against
  // self-shadowing.
  v_shadow = (u_light_matrix * vec4(world + u_normal_offset * normal, 1.0)).xyz;
#endif
  gl_Position = u_view_projection * vec4(world, 1.0);
}
)";

constexpr const char* kLitFragmentShader = R"(
in vec3 v_normal;
in vec2 v_uv;
flat in vec3 v_colour;
flat in uint v_segment;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out uint o_segment;
// Half vectors for a viewer at infinity along the optical axis: constant per
// frame, so no per-pixel view vector and no position varying.
uniform vec3 u_key_half;
uniform vec3 u_fill_half;
#ifdef SHADOWS
in vec3 v_shadow;
uniform sampler2DShadow u_shadow_map;
#endif
#ifdef TEXTURED
uniform sampler2D u_texture;
#endif

float Shine(float x) {
  for (int i = 0; i < SHININESS_SQUARINGS; ++i) x *= x;
  return x;
}

void main() {
  vec3 n = normalize(v_normal);
  float key = max(dot(n, KEY_TO_LIGHT), 0.0);
  float fill = max(dot(n, FILL_TO_LIGHT), 0.0);
  float visibility = 1.0;
#ifdef SHADOWS
  // Faces turned away from the key light need no lookup. The reference depth
  // is clamped (float depth maps do not clamp it): points beyond the light
  // volume's far end are shadowed only by casters in front of them.
  if (key > 0.0) visibility = texture(u_shadow_map, vec3(v_shadow.xy, min(v_shadow.z, 1.0)));
#endif
#ifdef TEXTURED
  vec3 albedo = texture(u_texture, v_uv).rgb;
  vec3 colour = albedo * (TEXTURE_AMBIENT + TEXTURE_KEY * key * visibility + TEXTURE_FILL * fill);
#else
  float key_specular = key > 0.0 ? Shine(max(dot(n, u_key_half), 0.0)) : 0.0;
  float fill_specular = fill > 0.0 ? Shine(max(dot(n, u_fill_half), 0.0)) : 0.0;
  vec3 colour = v_colour * (AMBIENT + KEY_DIFFUSE * key * visibility + FILL_DIFFUSE * fill) +
                vec3(SPECULAR * (key_specular * visibility + fill_specular));
#endif
  o_colour = vec4(colour, 1.0);
  o_segment = v_segment;
}
)";

constexpr const char* kShadowVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 3) in vec4 a_model0;
layout(location = 4) in vec4 a_model1;
layout(location = 5) in vec4 a_model2;
uniform mat4 u_light_clip;
void main() {
  vec4 p = vec4(a_position, 1.0);
  gl_Position = u_light_clip * vec4(dot(a_model0, p), dot(a_model1, p), dot(a_model2, p), 1.0);
}
)";

constexpr const char* kShadowFragmentShader = R"(
void main() {}
)";

std::string Vec3(const Eigen::Vector3d& v) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), "vec3(%.9f, %.9f, %.9f)", v.x(), v.y(), v.z());
  return buffer;
}

std::string Float(float v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6f", v);
  return buffer;
}

// The #version line, the variant's switches and the lighting constants.
std::string Preamble(bool textured, bool shadows) {
  std::string s = "#version 330 core\n";
  if (textured) s += "#define TEXTURED\n";
  if (shadows) s += "#define SHADOWS\n";
  auto define = [&s](const char* name, const std::string& value) {
    s += std::string("#define ") + name + " " + value + "\n";
  };
  define("KEY_TO_LIGHT", Vec3(ToLight(kKeyLightDirection)));
  define("FILL_TO_LIGHT", Vec3(ToLight(kFillLightDirection)));
  define("AMBIENT", Float(kAmbient));
  define("KEY_DIFFUSE", Float(kKeyDiffuse));
  define("FILL_DIFFUSE", Float(kFillDiffuse));
  define("SPECULAR", Float(kSpecular));
  define("SHININESS_SQUARINGS", std::to_string(kShininessSquarings));
  define("TEXTURE_AMBIENT", Float(kTextureAmbient));
  define("TEXTURE_KEY", Float(kTextureKeyDiffuse));
  define("TEXTURE_FILL", Float(kTextureFillDiffuse));
  return s;
}

GLuint Compile(GLenum stage, const std::string& source) {
  const GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[4096] = {0};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string("renderer: internal shader failed to compile: ") + log);
  }
  return shader;
}

GLuint Link(const std::string& preamble, const char* vertex, const char* fragment) {
  const GLuint vs = Compile(GL_VERTEX_SHADER, preamble + vertex);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, preamble + fragment);
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[4096] = {0};
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    glDeleteProgram(program);
    throw std::runtime_error(std::string("renderer: internal shader program failed to link: ") +
                             log);
  }
  return program;
}

}  // namespace

Eigen::Vector3d ToLight(const double (&direction)[3]) {
  return -Eigen::Vector3d(direction[0], direction[1], direction[2]).normalized();
}

GLuint BuildLitProgram(bool textured, bool shadows) {
  const GLuint program = Link(Preamble(textured, shadows), kLitVertexShader, kLitFragmentShader);
  glUseProgram(program);
  const GLint texture = glGetUniformLocation(program, "u_texture");
  if (texture >= 0) glUniform1i(texture, kPictureTextureUnit);
  const GLint shadow_map = glGetUniformLocation(program, "u_shadow_map");
  if (shadow_map >= 0) glUniform1i(shadow_map, kShadowTextureUnit);
  glUseProgram(0);
  return program;
}

GLuint BuildShadowProgram() {
  return Link(Preamble(/*textured=*/false, /*shadows=*/false), kShadowVertexShader,
              kShadowFragmentShader);
}

}  // namespace wiser::scenes::render
