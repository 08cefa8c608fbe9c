// Offscreen renderer (see renderer.h): one OSMesa/llvmpipe context per
// Renderer, all static geometry in one vertex/index buffer uploaded at
// construction, and per frame only the per-shape instance data (model and
// normal matrices, colour, segment id) in one instance buffer.
//
// Why it is laid out this way: llvmpipe pays a large fixed cost per draw call
// and state change, so shapes are sorted once by (mesh, texture) and each group
// is drawn with a single instanced call; a frame of the WISER scene is about
// ten draws. Within each group robot shapes come first, so the robot-only mode
// draws a prefix of the same groups. Colour and segment id are written in one
// pass to two attachments of a framebuffer object (one per image size), and
// depth is linearised from the depth buffer on readback.
#include "scenes/render/renderer.h"

// osmesa.h includes GL/gl.h; glext.h adds the core-profile prototypes
// (GL_GLEXT_PROTOTYPES), which libOSMesa exports itself: no loader needed.
#include <GL/osmesa.h>
#include <GL/glext.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "scenes/render/meshes.h"

namespace wiser::scenes {
namespace {

using render::Mesh;
using render::MeshVertex;

// Lighting, shared by all programs (injected into the shaders as #defines).
// Directions are those the light travels in; the key light casts shadows.
// The intensities keep a white surface facing up at about 0.9 (not clipped)
// and a coloured cube's lit faces saturated.
constexpr double kKeyLightDirection[3] = {1, 1, -1};
constexpr double kFillLightDirection[3] = {0, 0, -1};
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

// Backgrounds: a neutral light grey-blue sky for full renders, black for
// robot-only renders.
constexpr float kSkyColour[4] = {0.78f, 0.81f, 0.86f, 1.0f};
constexpr float kBlack[4] = {0.0f, 0.0f, 0.0f, 1.0f};

// Shadow-map offsets against self-shadowing ("acne"): the receiving point is
// pushed along its normal by this many shadow-map texels, and the shadow pass
// applies a slope-scaled polygon offset.
constexpr float kShadowNormalOffsetTexels = 1.5f;
constexpr float kShadowSlopeOffset = 1.5f;
constexpr float kShadowConstantOffset = 4.0f;
constexpr GLenum kShadowMapFormat = GL_DEPTH_COMPONENT32F;
// The light volume is padded by the margin and snapped to the grid.
constexpr double kLightVolumeMargin_m = 1e-3;
constexpr double kLightVolumeGrid_m = 0.05;

// Indices of the fixed meshes in the shared buffers.
enum FixedMesh { kBoxMesh = 0, kCylinderMesh = 1, kSphereMesh = 2, kPlaneMesh = 3 };

// Per-shape data streamed each frame, one instanced vertex attribute set.
struct InstanceGpu {
  float model[12];          // rows of the 3x4 world-from-unit-mesh matrix
  float normal[9];          // columns of the 3x3 normal matrix (inverse transpose)
  float colour[3];          // linear RGB albedo in [0, 1]
  std::uint32_t segment;    // segment id of the owning body
};
static_assert(sizeof(InstanceGpu) == 100, "instance layout is fixed by the attribute pointers");

// Attribute locations, shared between the C++ side and the shaders.
enum Attribute : GLuint {
  kPosition = 0,
  kNormal = 1,
  kUv = 2,
  kModelRow0 = 3,  // .. 5
  kNormalCol0 = 6, // .. 8
  kColour = 9,
  kSegment = 10,
};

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

uniform mat4 u_view_projection;  // world -> clip
out vec3 v_normal;               // world
out vec2 v_uv;
flat out vec3 v_colour;
flat out uint v_segment;
#ifdef SHADOWS
uniform mat4 u_light_matrix;     // world -> shadow map [0, 1]^3
uniform float u_normal_offset;   // metres
out vec3 v_shadow;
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
// Blinn-Phong half vectors for a viewer at infinity along the optical axis
// (constant per frame: no per-pixel view vector, no position varying).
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
  // Depth beyond the light volume's far end is clamped (float depth maps do
  // not clamp the reference): such points are shadowed only by casters.
  // Faces turned away from the key light need no lookup.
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
uniform mat4 u_light_clip;  // world -> light clip space
void main() {
  vec4 p = vec4(a_position, 1.0);
  gl_Position = u_light_clip * vec4(dot(a_model0, p), dot(a_model1, p), dot(a_model2, p), 1.0);
}
)";

constexpr const char* kShadowFragmentShader = R"(
void main() {}
)";

std::string GlslVec3(const Eigen::Vector3d& v) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), "vec3(%.9f, %.9f, %.9f)", v.x(), v.y(), v.z());
  return buffer;
}

Eigen::Vector3d ToLight(const double (&direction)[3]) {
  return -Eigen::Vector3d(direction[0], direction[1], direction[2]).normalized();
}

// The #version line and lighting constants every shader starts with.
std::string ShaderPreamble(bool textured, bool shadows) {
  std::string s = "#version 330 core\n";
  if (textured) s += "#define TEXTURED\n";
  if (shadows) s += "#define SHADOWS\n";
  auto define = [&s](const char* name, const std::string& value) {
    s += std::string("#define ") + name + " " + value + "\n";
  };
  auto number = [](float v) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.6f", v);
    return std::string(buffer);
  };
  define("KEY_TO_LIGHT", GlslVec3(ToLight(kKeyLightDirection)));
  define("FILL_TO_LIGHT", GlslVec3(ToLight(kFillLightDirection)));
  define("AMBIENT", number(kAmbient));
  define("KEY_DIFFUSE", number(kKeyDiffuse));
  define("FILL_DIFFUSE", number(kFillDiffuse));
  define("SPECULAR", number(kSpecular));
  define("SHININESS_SQUARINGS", std::to_string(kShininessSquarings));
  define("TEXTURE_AMBIENT", number(kTextureAmbient));
  define("TEXTURE_KEY", number(kTextureKeyDiffuse));
  define("TEXTURE_FILL", number(kTextureFillDiffuse));
  return s;
}

GLuint CompileShader(GLenum stage, const std::string& source) {
  const GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[4096] = {0};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("renderer: internal shader failed to compile: ") + log);
  }
  return shader;
}

GLuint LinkProgram(const std::string& preamble, const char* vertex, const char* fragment) {
  const GLuint vs = CompileShader(GL_VERTEX_SHADER, preamble + vertex);
  const GLuint fs = CompileShader(GL_FRAGMENT_SHADER, preamble + fragment);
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
    throw std::runtime_error(std::string("renderer: internal shader program failed to link: ") + log);
  }
  return program;
}

const char* ShapeName(ShapeType type) {
  switch (type) {
    case ShapeType::kBox: return "box";
    case ShapeType::kCylinder: return "cylinder";
    case ShapeType::kSphere: return "sphere";
    case ShapeType::kCapsule: return "capsule";
    case ShapeType::kPlane: return "plane";
  }
  return "unknown shape";
}

std::string FormatVector(const Eigen::Vector3d& v) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), "(%g, %g, %g)", v.x(), v.y(), v.z());
  return buffer;
}

std::string BodyLabel(const VisualBody& body, std::size_t index) {
  return "body " + std::to_string(index) + " '" + body.name + "'";
}

// Checks what the constructor needs of the scene; throws std::invalid_argument
// naming the first bad value.
void ValidateScene(const SceneVisuals& visuals) {
  for (std::size_t t = 0; t < visuals.textures.size(); ++t) {
    const ImageRgb8& image = visuals.textures[t];
    if (image.width <= 0 || image.height <= 0 ||
        image.data.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
      throw std::invalid_argument("renderer: texture " + std::to_string(t) + " is empty or malformed (" +
                                  std::to_string(image.width) + "x" + std::to_string(image.height) + ", " +
                                  std::to_string(image.data.size()) +
                                  " bytes); valid: width, height > 0 and width * height * 3 bytes");
    }
  }
  for (std::size_t b = 0; b < visuals.bodies.size(); ++b) {
    const VisualBody& body = visuals.bodies[b];
    if (body.segment_id == 0) {
      throw std::invalid_argument("renderer: " + BodyLabel(body, b) +
                                  " has segment_id 0; valid: 1..65535 (0 is the background)");
    }
    for (std::size_t g = 0; g < body.geometries.size(); ++g) {
      const VisualGeometry& geometry = body.geometries[g];
      const Shape& shape = geometry.shape;
      const std::string where = BodyLabel(body, b) + " geometry " + std::to_string(g);
      const Eigen::Vector3d& d = shape.dims;
      bool dims_ok = d.allFinite();
      const char* valid = "";
      switch (shape.type) {
        case ShapeType::kBox:
          dims_ok = dims_ok && (d.array() > 0).all();
          valid = "half extents x, y, z > 0";
          break;
        case ShapeType::kCylinder:
          dims_ok = dims_ok && d.x() > 0 && d.y() > 0;
          valid = "radius > 0 and half length > 0";
          break;
        case ShapeType::kSphere:
          dims_ok = dims_ok && d.x() > 0;
          valid = "radius > 0";
          break;
        case ShapeType::kCapsule:
          dims_ok = dims_ok && d.x() > 0 && d.y() >= 0;
          valid = "radius > 0 and half length >= 0";
          break;
        case ShapeType::kPlane:
          dims_ok = dims_ok && d.x() > 0 && d.y() > 0;
          valid = "half extents x, y > 0";
          break;
      }
      if (!dims_ok) {
        throw std::invalid_argument("renderer: " + where + " (" + ShapeName(shape.type) + ") has dims " +
                                    FormatVector(d) + "; valid: " + valid);
      }
      if (geometry.texture == -1) continue;
      if (geometry.texture < -1 || geometry.texture >= static_cast<int>(visuals.textures.size())) {
        throw std::invalid_argument(
            "renderer: " + where + " has texture index " + std::to_string(geometry.texture) +
            "; valid: -1 (none) or 0.." + std::to_string(static_cast<int>(visuals.textures.size()) - 1) +
            " (the scene has " + std::to_string(visuals.textures.size()) + " textures)");
      }
      if (shape.type != ShapeType::kPlane) {
        throw std::invalid_argument("renderer: " + where + " is a " + ShapeName(shape.type) +
                                    " with texture " + std::to_string(geometry.texture) +
                                    "; only planes can be textured");
      }
    }
  }
}

// OpenCV camera frame C -> clip space for the pinhole intrinsics: a point at
// p_C projects to image coordinates u = fx x/z + cx (right) and v = fy y/z + cy
// (down from the top edge), where pixel (i, j) spans [i, i+1) x [j, j+1), so
// its centre is at (i + 0.5, j + 0.5). GL's window y runs bottom-up, which the
// readback flips.
Eigen::Matrix4d ProjectionFromCamera(const CameraSpec& camera) {
  const double w = camera.width;
  const double h = camera.height;
  const double n = camera.near_m;
  const double f = camera.far_m;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * camera.fx() / w;
  P(0, 2) = (2.0 * camera.cx() - w) / w;
  P(1, 1) = -2.0 * camera.fy() / h;
  P(1, 2) = (h - 2.0 * camera.cy()) / h;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = 1.0;
  return P;
}

// An OSMesa context that is destroyed (with all its GL objects) on scope exit.
class Context {
 public:
  Context() {
    // Two llvmpipe rasterizer threads are slower than one at these image
    // sizes; the driver reads the variable when the first context is made.
    setenv("LP_NUM_THREADS", "1", /*overwrite=*/0);
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA,
                              OSMESA_DEPTH_BITS, 0,
                              OSMESA_STENCIL_BITS, 0,
                              OSMESA_ACCUM_BITS, 0,
                              OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION, 3,
                              OSMESA_CONTEXT_MINOR_VERSION, 3,
                              0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (context_ == nullptr) context_ = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
    if (context_ == nullptr) {
      throw std::runtime_error(
          "renderer: could not create an OSMesa context (OSMesaCreateContextAttribs with an OpenGL 3.3 "
          "core profile and OSMesaCreateContextExt both failed); the renderer needs Mesa's OSMesa with "
          "the llvmpipe driver (Debian: libosmesa6)");
    }
    MakeCurrent();
  }
  ~Context() {
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // All drawing goes to framebuffer objects; the context's own buffer is a
  // 1x1 placeholder that OSMesa requires to make the context current.
  void MakeCurrent() {
    if (OSMesaGetCurrentContext() == context_) return;
    if (!OSMesaMakeCurrent(context_, placeholder_.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throw std::runtime_error("renderer: OSMesaMakeCurrent failed; the renderer needs OSMesa (llvmpipe)");
    }
  }

 private:
  OSMesaContext context_ = nullptr;
  std::array<std::uint8_t, 4> placeholder_{};
};

std::string GlString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s == nullptr ? std::string() : std::string(s);
}

}  // namespace

struct Renderer::Impl {
  // One shape of the scene, in draw order.
  struct Instance {
    int body = 0;
    Eigen::Isometry3d X_BS;
    Eigen::Vector3d scale;          // unit mesh -> shape
    Eigen::Vector3d mesh_extent;    // half extents of the unit mesh's bounding box
    int mesh = 0;
    int texture = -1;
    bool is_robot = false;
    Eigen::Vector3f colour;
    std::uint16_t segment_id = 0;
  };
  // Where a mesh lives in the shared vertex and index buffers.
  struct MeshRange {
    GLint base_vertex = 0;
    GLsizei first_index = 0;
    GLsizei index_count = 0;
  };
  // A run of instances with the same mesh and texture: one instanced draw.
  // The first robot_count instances are robot shapes.
  struct DrawGroup {
    int mesh = 0;
    int texture = -1;
    GLuint first_instance = 0;
    GLsizei count = 0;
    GLsizei robot_count = 0;
  };
  struct LitProgram {
    GLuint id = 0;
    GLint view_projection = -1;
    GLint key_half = -1;
    GLint fill_half = -1;
    GLint light_matrix = -1;
    GLint normal_offset = -1;
  };
  // Orthographic volume of the key light's shadow map, in the light frame.
  struct LightVolume {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero();
    Eigen::Vector3d hi = Eigen::Vector3d::Zero();
    bool operator==(const LightVolume& other) const { return lo == other.lo && hi == other.hi; }
  };
  // Framebuffer for one image size: colour, segment id and depth.
  struct Target {
    GLuint fbo = 0;
    GLuint colour = 0;
    GLuint segment = 0;
    GLuint depth = 0;
  };

  Impl(const SceneVisuals& visuals, RendererOptions options);
  void BuildGeometry(const SceneVisuals& visuals);
  void BuildPrograms();
  void BuildShadowMap();
  void UploadInstances(const std::vector<Eigen::Isometry3d>& X_WB);
  LightVolume FitLightVolume(const std::vector<Eigen::Isometry3d>& X_WB) const;
  void DrawCasters(GLuint fbo, bool base);
  void RenderShadowMap(const std::vector<Eigen::Isometry3d>& X_WB);
  Target& TargetFor(int width, int height);
  void Validate(const CameraSpec& camera, const std::vector<Eigen::Isometry3d>& X_WB) const;
  RenderOutput Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                      const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request);

  RendererOptions options;
  std::size_t body_count = 0;
  Context context;  // declared before every GL name, which it owns
  std::string gl_renderer;
  std::string gl_version;
  GLint max_image_size = 0;

  GLuint vao = 0;
  GLuint vertex_buffer = 0;
  GLuint index_buffer = 0;
  GLuint instance_buffer = 0;
  std::vector<MeshRange> meshes;         // by mesh index
  std::vector<MeshRange> shadow_meshes;  // coarse twins, same index
  std::vector<Instance> instances;
  std::vector<DrawGroup> groups;
  std::vector<GLuint> textures;
  std::vector<InstanceGpu> instance_data;  // scratch, reused per frame

  LitProgram lit[2][2];  // [textured][shadows]
  GLuint shadow_program = 0;
  GLint shadow_light_clip = -1;
  // Key-light shadow map: shadow_* is sampled by the lit pass, base_* holds
  // the casters that were still when it was made (see RenderShadowMap).
  GLuint shadow_texture = 0;
  GLuint shadow_fbo = 0;
  GLuint base_texture = 0;
  GLuint base_fbo = 0;
  Eigen::Matrix4d light_matrix = Eigen::Matrix4d::Identity();  // world -> [0, 1]^3
  Eigen::Matrix4f light_clip = Eigen::Matrix4f::Identity();    // world -> light clip space
  float normal_offset_m = 0;
  std::vector<Eigen::Isometry3d> shadow_poses;  // poses of the current map
  bool shadow_valid = false;
  LightVolume base_volume;
  std::vector<Eigen::Isometry3d> base_poses;  // poses the base map was drawn with
  std::vector<char> in_base;                  // per body: drawn into the base map
  bool base_valid = false;
  std::vector<InstanceGpu> caster_data;       // scratch for DrawCasters
  std::vector<DrawGroup> caster_draws;        // scratch for DrawCasters

  std::map<std::pair<int, int>, Target> targets;
  std::vector<std::uint8_t> rgba_scratch;
  std::vector<float> depth_scratch;
  std::vector<std::uint16_t> segment_scratch;
};

Renderer::Impl::Impl(const SceneVisuals& visuals, RendererOptions options_in)
    : options(options_in), body_count(visuals.bodies.size()), context() {
  gl_renderer = GlString(GL_RENDERER);
  gl_version = GlString(GL_VERSION);
  int major = 0;
  int minor = 0;
  if (std::sscanf(gl_version.c_str(), "%d.%d", &major, &minor) != 2 || major * 10 + minor < 43) {
    throw std::runtime_error("renderer: OpenGL 4.3 or newer is needed (instanced draws with a base "
                             "instance, image copies), the OSMesa context reports '" +
                             gl_version + "' (" + gl_renderer + ")");
  }
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_image_size);
  BuildGeometry(visuals);
  BuildPrograms();
  if (options.shadows) BuildShadowMap();

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (glGetError() != GL_NO_ERROR) {
    throw std::runtime_error("renderer: OpenGL error while setting up (" + gl_renderer + ", " + gl_version + ")");
  }
}

void Renderer::Impl::BuildGeometry(const SceneVisuals& visuals) {
  // Meshes 0..3 are fixed (FixedMesh); capsules get one mesh per distinct
  // length/radius ratio. Each has a coarser twin for the shadow pass.
  std::vector<Mesh> mesh_list = {render::UnitBox(), render::UnitCylinder(), render::UnitSphere(),
                                 render::UnitPlane()};
  std::vector<Mesh> shadow_mesh_list = {
      render::UnitBox(), render::UnitCylinder(render::kShadowRoundSlices),
      render::UnitSphere(render::kShadowRoundSlices, render::kShadowSphereStacks), render::UnitPlane()};
  std::vector<Eigen::Vector3d> extents = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 0}};
  std::map<double, int> capsule_meshes;  // length / radius -> mesh index

  for (std::size_t b = 0; b < visuals.bodies.size(); ++b) {
    const VisualBody& body = visuals.bodies[b];
    for (const VisualGeometry& geometry : body.geometries) {
      const Eigen::Vector3d& d = geometry.shape.dims;
      Instance instance;
      instance.body = static_cast<int>(b);
      instance.X_BS = geometry.shape.X_BS;
      instance.texture = geometry.texture;
      instance.is_robot = body.is_robot;
      instance.colour = geometry.rgba.head<3>().cwiseMax(0.0f).cwiseMin(1.0f);
      instance.segment_id = body.segment_id;
      switch (geometry.shape.type) {
        case ShapeType::kBox:
          instance.mesh = kBoxMesh;
          instance.scale = d;
          break;
        case ShapeType::kCylinder:
          instance.mesh = kCylinderMesh;
          instance.scale = {d.x(), d.x(), d.y()};
          break;
        case ShapeType::kSphere:
          instance.mesh = kSphereMesh;
          instance.scale = {d.x(), d.x(), d.x()};
          break;
        case ShapeType::kCapsule: {
          const double ratio = d.y() / d.x();
          auto [it, inserted] = capsule_meshes.try_emplace(ratio, static_cast<int>(mesh_list.size()));
          if (inserted) {
            mesh_list.push_back(render::UnitCapsule(ratio));
            shadow_mesh_list.push_back(
                render::UnitCapsule(ratio, render::kShadowRoundSlices, render::kShadowCapStacks));
            extents.emplace_back(1, 1, 1 + ratio);
          }
          instance.mesh = it->second;
          instance.scale = {d.x(), d.x(), d.x()};
          break;
        }
        case ShapeType::kPlane:
          instance.mesh = kPlaneMesh;
          instance.scale = {d.x(), d.y(), 1.0};
          break;
      }
      instance.mesh_extent = extents[instance.mesh];
      instances.push_back(instance);
    }
  }

  // Draw order. Shapes with the same mesh and texture form one group (one
  // draw). llvmpipe skips shading where the depth test already failed, so
  // small (usually near, occluding) shapes go first and large receivers such
  // as the table last: groups by their largest shape, ascending; within a
  // group robot shapes first (the robot-only mode draws that prefix), then by
  // size. Ties keep scene order, so the frame is a fixed function of the scene.
  auto size = [](const Instance& instance) { return instance.scale.cwiseProduct(instance.mesh_extent).norm(); };
  std::map<std::pair<int, int>, double> group_size;  // (mesh, texture) -> largest shape
  for (const Instance& instance : instances) {
    double& largest = group_size[{instance.mesh, instance.texture}];
    largest = std::max(largest, size(instance));
  }
  std::stable_sort(instances.begin(), instances.end(), [&](const Instance& a, const Instance& b) {
    const double group_a = group_size.at({a.mesh, a.texture});
    const double group_b = group_size.at({b.mesh, b.texture});
    if (group_a != group_b) return group_a < group_b;
    if (a.mesh != b.mesh) return a.mesh < b.mesh;
    if (a.texture != b.texture) return a.texture < b.texture;
    if (a.is_robot != b.is_robot) return a.is_robot;
    return size(a) < size(b);
  });
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Instance& instance = instances[i];
    if (groups.empty() || groups.back().mesh != instance.mesh || groups.back().texture != instance.texture) {
      groups.push_back(DrawGroup{instance.mesh, instance.texture, static_cast<GLuint>(i), 0, 0});
    }
    DrawGroup& group = groups.back();
    ++group.count;
    if (instance.is_robot) ++group.robot_count;
  }

  std::vector<MeshVertex> vertices;
  std::vector<std::uint32_t> indices;
  auto append = [&vertices, &indices](const Mesh& mesh) {
    const MeshRange range{static_cast<GLint>(vertices.size()), static_cast<GLsizei>(indices.size()),
                          static_cast<GLsizei>(mesh.indices.size())};
    vertices.insert(vertices.end(), mesh.vertices.begin(), mesh.vertices.end());
    indices.insert(indices.end(), mesh.indices.begin(), mesh.indices.end());
    return range;
  };
  for (const Mesh& mesh : mesh_list) meshes.push_back(append(mesh));
  for (const Mesh& mesh : shadow_mesh_list) shadow_meshes.push_back(append(mesh));

  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vertex_buffer);
  glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(MeshVertex)), vertices.data(),
               GL_STATIC_DRAW);
  const auto stride = static_cast<GLsizei>(sizeof(MeshVertex));
  glEnableVertexAttribArray(kPosition);
  glVertexAttribPointer(kPosition, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(offsetof(MeshVertex, position)));
  glEnableVertexAttribArray(kNormal);
  glVertexAttribPointer(kNormal, 3, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(offsetof(MeshVertex, normal)));
  glEnableVertexAttribArray(kUv);
  glVertexAttribPointer(kUv, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offsetof(MeshVertex, uv)));

  glGenBuffers(1, &index_buffer);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer);  // recorded in the VAO
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)),
               indices.data(), GL_STATIC_DRAW);

  instance_data.resize(instances.size());
  glGenBuffers(1, &instance_buffer);
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  // The frame's instances, then room for the shadow pass's compacted copies.
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<std::size_t>(2 * instances.size(), 1) * sizeof(InstanceGpu)),
               nullptr, GL_STREAM_DRAW);
  const auto istride = static_cast<GLsizei>(sizeof(InstanceGpu));
  for (GLuint k = 0; k < 3; ++k) {
    glEnableVertexAttribArray(kModelRow0 + k);
    glVertexAttribPointer(kModelRow0 + k, 4, GL_FLOAT, GL_FALSE, istride,
                          reinterpret_cast<const void*>(offsetof(InstanceGpu, model) + 16 * k));
    glVertexAttribDivisor(kModelRow0 + k, 1);
    glEnableVertexAttribArray(kNormalCol0 + k);
    glVertexAttribPointer(kNormalCol0 + k, 3, GL_FLOAT, GL_FALSE, istride,
                          reinterpret_cast<const void*>(offsetof(InstanceGpu, normal) + 12 * k));
    glVertexAttribDivisor(kNormalCol0 + k, 1);
  }
  glEnableVertexAttribArray(kColour);
  glVertexAttribPointer(kColour, 3, GL_FLOAT, GL_FALSE, istride,
                        reinterpret_cast<const void*>(offsetof(InstanceGpu, colour)));
  glVertexAttribDivisor(kColour, 1);
  glEnableVertexAttribArray(kSegment);
  glVertexAttribIPointer(kSegment, 1, GL_UNSIGNED_INT, istride,
                         reinterpret_cast<const void*>(offsetof(InstanceGpu, segment)));
  glVertexAttribDivisor(kSegment, 1);

  // Pictures: top row first in memory lands at t = 0, which the plane maps to
  // its +y edge (see UnitPlane). Trilinear mipmaps keep them legible small.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (const ImageRgb8& image : visuals.textures) {
    GLuint texture = 0;
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.width, image.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 image.data.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    textures.push_back(texture);
  }
}

void Renderer::Impl::BuildPrograms() {
  for (int textured = 0; textured < 2; ++textured) {
    for (int shadows = 0; shadows < 2; ++shadows) {
      LitProgram& p = lit[textured][shadows];
      p.id = LinkProgram(ShaderPreamble(textured != 0, shadows != 0), kLitVertexShader, kLitFragmentShader);
      p.view_projection = glGetUniformLocation(p.id, "u_view_projection");
      p.key_half = glGetUniformLocation(p.id, "u_key_half");
      p.fill_half = glGetUniformLocation(p.id, "u_fill_half");
      p.light_matrix = glGetUniformLocation(p.id, "u_light_matrix");
      p.normal_offset = glGetUniformLocation(p.id, "u_normal_offset");
      glUseProgram(p.id);
      // Texture unit 0: the picture; unit 1: the shadow map.
      const GLint texture = glGetUniformLocation(p.id, "u_texture");
      if (texture >= 0) glUniform1i(texture, 0);
      const GLint shadow_map = glGetUniformLocation(p.id, "u_shadow_map");
      if (shadow_map >= 0) glUniform1i(shadow_map, 1);
    }
  }
  shadow_program = LinkProgram(ShaderPreamble(false, false), kShadowVertexShader, kShadowFragmentShader);
  shadow_light_clip = glGetUniformLocation(shadow_program, "u_light_clip");
}

void Renderer::Impl::BuildShadowMap() {
  const int size = options.shadow_map_size;
  auto make_map = [size](GLuint& texture, GLuint& fbo) {
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexImage2D(GL_TEXTURE_2D, 0, kShadowMapFormat, size, size, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
    // Linear filtering with comparison = 2x2 percentage-closer filtering.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    // Outside the map nothing casts: a border depth of 1 reads as lit.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const float border[4] = {1, 1, 1, 1};
    glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, border);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, texture, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("renderer: the shadow-map framebuffer is incomplete (size " + std::to_string(size) +
                               ")");
    }
  };
  make_map(shadow_texture, shadow_fbo);
  make_map(base_texture, base_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glBindTexture(GL_TEXTURE_2D, 0);
  in_base.assign(body_count, 0);
}

void Renderer::Impl::UploadInstances(const std::vector<Eigen::Isometry3d>& X_WB) {
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Instance& instance = instances[i];
    const Eigen::Isometry3d X_WS = X_WB[instance.body] * instance.X_BS;
    const Eigen::Matrix3d linear = X_WS.linear() * instance.scale.asDiagonal();
    const Eigen::Matrix3d normal = linear.inverse().transpose();
    InstanceGpu& gpu = instance_data[i];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) gpu.model[4 * r + c] = static_cast<float>(linear(r, c));
      gpu.model[4 * r + 3] = static_cast<float>(X_WS.translation()[r]);
    }
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) gpu.normal[3 * c + r] = static_cast<float>(normal(r, c));
      gpu.colour[c] = instance.colour[c];
    }
    gpu.segment = instance.segment_id;
  }
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(instance_data.size() * sizeof(InstanceGpu)),
                  instance_data.data());
}

namespace {

bool SamePoses(const std::vector<Eigen::Isometry3d>& a, const std::vector<Eigen::Isometry3d>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](const auto& x, const auto& y) {
           return x.matrix() == y.matrix();
         });
}

// Rotation from world to the key light's frame L, whose z axis points towards
// the light (the light looks along -z_L).
Eigen::Matrix3d KeyLightRotation() {
  const Eigen::Vector3d z_L = ToLight(kKeyLightDirection);
  const Eigen::Vector3d x_L = Eigen::Vector3d::UnitZ().cross(z_L).normalized();
  Eigen::Matrix3d R_LW;
  R_LW.row(0) = x_L;
  R_LW.row(1) = z_L.cross(x_L);
  R_LW.row(2) = z_L;
  return R_LW;
}

}  // namespace

Renderer::Impl::LightVolume Renderer::Impl::FitLightVolume(const std::vector<Eigen::Isometry3d>& X_WB) const {
  // Planes (table tops, cards, floors) receive shadows but cast none: the
  // volume bounds the other shapes, which covers every shadow they cast, so a
  // large floor does not dilute the map. Receivers outside it read as lit.
  const Eigen::Matrix3d R_LW = KeyLightRotation();
  LightVolume volume{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                     Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
  bool any_caster = false;
  for (const Instance& instance : instances) {
    if (instance.mesh == kPlaneMesh) continue;
    any_caster = true;
    const Eigen::Isometry3d X_WS = X_WB[instance.body] * instance.X_BS;
    const Eigen::Vector3d e = instance.scale.cwiseProduct(instance.mesh_extent);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p_S((corner & 1) ? e.x() : -e.x(), (corner & 2) ? e.y() : -e.y(),
                                (corner & 4) ? e.z() : -e.z());
      const Eigen::Vector3d p_L = R_LW * (X_WS * p_S);
      volume.lo = volume.lo.cwiseMin(p_L);
      volume.hi = volume.hi.cwiseMax(p_L);
    }
  }
  if (!any_caster) return LightVolume{Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)};
  // Snapped outwards to a grid, so that moving casters rarely change the
  // volume and the static part of the map stays reusable (see
  // RenderShadowMap); still a function of the poses alone.
  volume.lo = ((volume.lo.array() - kLightVolumeMargin_m) / kLightVolumeGrid_m).floor() * kLightVolumeGrid_m;
  volume.hi = ((volume.hi.array() + kLightVolumeMargin_m) / kLightVolumeGrid_m).ceil() * kLightVolumeGrid_m;
  return volume;
}

void Renderer::Impl::DrawCasters(GLuint fbo, bool base) {
  // Casters of the wanted kind, compacted per mesh after the frame's own
  // instances in the instance buffer (the draws address them by base instance).
  caster_data.clear();
  caster_draws.clear();
  for (const DrawGroup& group : groups) {
    if (group.mesh == kPlaneMesh) continue;
    const std::size_t first = caster_data.size();
    for (GLuint i = group.first_instance; i < group.first_instance + static_cast<GLuint>(group.count); ++i) {
      if ((in_base[instances[i].body] != 0) == base) caster_data.push_back(instance_data[i]);
    }
    if (caster_data.size() > first) {
      caster_draws.push_back(DrawGroup{group.mesh, -1, static_cast<GLuint>(instances.size() + first),
                                       static_cast<GLsizei>(caster_data.size() - first), 0});
    }
  }
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, options.shadow_map_size, options.shadow_map_size);
  if (caster_draws.empty()) return;
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(instances.size() * sizeof(InstanceGpu)),
                  static_cast<GLsizeiptr>(caster_data.size() * sizeof(InstanceGpu)), caster_data.data());
  glUseProgram(shadow_program);
  glUniformMatrix4fv(shadow_light_clip, 1, GL_FALSE, light_clip.data());
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(kShadowSlopeOffset, kShadowConstantOffset);
  for (const DrawGroup& draw : caster_draws) {
    const MeshRange& mesh = shadow_meshes[draw.mesh];
    glDrawElementsInstancedBaseVertexBaseInstance(
        GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT,
        reinterpret_cast<const void*>(static_cast<std::uintptr_t>(mesh.first_index) * sizeof(std::uint32_t)),
        draw.count, mesh.base_vertex, draw.first_instance);
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
}

void Renderer::Impl::RenderShadowMap(const std::vector<Eigen::Isometry3d>& X_WB) {
  // Several cameras usually render one state: the map is kept while the poses
  // stay bitwise the same.
  if (shadow_valid && SamePoses(X_WB, shadow_poses)) return;

  const LightVolume volume = FitLightVolume(X_WB);
  const Eigen::Matrix3d R_LW = KeyLightRotation();
  const Eigen::Vector3d extent = volume.hi - volume.lo;
  // world -> [0, 1]^3: x, y across the map, depth 0 nearest the light.
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int k = 0; k < 2; ++k) {
    M.block<1, 3>(k, 0) = R_LW.row(k) / extent[k];
    M(k, 3) = -volume.lo[k] / extent[k];
  }
  M.block<1, 3>(2, 0) = -R_LW.row(2) / extent[2];
  M(2, 3) = volume.hi[2] / extent[2];
  light_matrix = M;
  Eigen::Matrix4d to_clip = Eigen::Matrix4d::Identity();
  to_clip.diagonal().head<3>().setConstant(2);
  to_clip.block<3, 1>(0, 3).setConstant(-1);
  light_clip = (to_clip * M).cast<float>();
  normal_offset_m =
      static_cast<float>(kShadowNormalOffsetTexels * std::max(extent.x(), extent.y()) / options.shadow_map_size);

  // Most of the scene (table, resting objects) does not move from frame to
  // frame, and filling its large area into the map costs more than the rest
  // of the frame. So the map is composed of a base map of the casters that
  // were still when it was made, copied, plus the moving casters drawn on top.
  // The depth test keeps the nearest depth whatever the split, and the copy is
  // exact, so the map is the same as one drawn from scratch.
  const bool base_usable =
      base_valid && volume == base_volume &&
      [&] {
        for (std::size_t b = 0; b < body_count; ++b) {
          if (in_base[b] && !(X_WB[b].matrix() == base_poses[b].matrix())) return false;
        }
        return true;
      }();
  const float one = 1.0f;
  if (!base_usable) {
    // Bodies that kept their pose since the previous map are presumed still.
    for (std::size_t b = 0; b < body_count; ++b) {
      in_base[b] = !shadow_valid || X_WB[b].matrix() == shadow_poses[b].matrix();
    }
    glBindFramebuffer(GL_FRAMEBUFFER, base_fbo);
    glClearBufferfv(GL_DEPTH, 0, &one);
    DrawCasters(base_fbo, /*base=*/true);
    base_poses = X_WB;
    base_volume = volume;
    base_valid = true;
    if (getenv("X_DEBUG")) fprintf(stderr, "base rebuild\n");
  }
  const int size = options.shadow_map_size;
  if (getenv("X_NOCOPY")) { glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo); glClearBufferfv(GL_DEPTH, 0, &one); } else
  glCopyImageSubData(base_texture, GL_TEXTURE_2D, 0, 0, 0, 0, shadow_texture, GL_TEXTURE_2D, 0, 0, 0, 0, size, size, 1);
  if (!getenv("X_NODYN")) DrawCasters(shadow_fbo, /*base=*/false);
  shadow_poses = X_WB;
  shadow_valid = true;
}

Renderer::Impl::Target& Renderer::Impl::TargetFor(int width, int height) {
  auto [it, inserted] = targets.try_emplace({width, height});
  Target& t = it->second;
  if (!inserted) return t;
  glGenFramebuffers(1, &t.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  GLuint buffers[3];
  glGenRenderbuffers(3, buffers);
  t.colour = buffers[0];
  t.segment = buffers[1];
  t.depth = buffers[2];
  glBindRenderbuffer(GL_RENDERBUFFER, t.colour);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.colour);
  glBindRenderbuffer(GL_RENDERBUFFER, t.segment);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_R16UI, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, t.segment);
  glBindRenderbuffer(GL_RENDERBUFFER, t.depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    targets.erase(it);
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", status);
    throw std::runtime_error("renderer: framebuffer for " + std::to_string(width) + "x" + std::to_string(height) +
                             " is incomplete (status " + code + ")");
  }
  return t;
}

void Renderer::Impl::Validate(const CameraSpec& camera, const std::vector<Eigen::Isometry3d>& X_WB) const {
  if (X_WB.size() != body_count) {
    throw std::invalid_argument("renderer: got " + std::to_string(X_WB.size()) + " body poses, scene has " +
                                std::to_string(body_count) + " bodies");
  }
  const std::string who = "renderer: camera '" + camera.name + "' ";
  if (camera.width <= 0 || camera.height <= 0) {
    throw std::invalid_argument(who + "size " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                " is not positive; valid: width, height > 0");
  }
  if (camera.width > max_image_size || camera.height > max_image_size) {
    throw std::invalid_argument(who + "size " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                " exceeds the renderer's maximum of " + std::to_string(max_image_size));
  }
  if (!(camera.fov_y_deg > 0 && camera.fov_y_deg < 180)) {
    throw std::invalid_argument(who + "fov_y_deg " + std::to_string(camera.fov_y_deg) +
                                " is outside (0, 180)");
  }
  if (!(camera.near_m > 0 && camera.far_m > camera.near_m && std::isfinite(camera.far_m))) {
    throw std::invalid_argument(who + "near_m " + std::to_string(camera.near_m) + " / far_m " +
                                std::to_string(camera.far_m) + " are invalid; valid: 0 < near_m < far_m < inf");
  }
}

RenderOutput Renderer::Impl::Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                                    const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request) {
  Validate(camera, X_WB);
  RenderOutput output;
  if (!request.rgb && !request.depth && !request.segmentation) return output;
  context.MakeCurrent();
  const int w = camera.width;
  const int h = camera.height;
  const bool robot_only = request.mode == RenderMode::kRobotOnly;
  // Shadows change colour only; depth and labels do not need the map.
  const bool shadows = !robot_only && options.shadows && request.rgb;

  glBindVertexArray(vao);
  UploadInstances(X_WB);
  if (shadows) RenderShadowMap(X_WB);
  if (getenv("X_SHADOW_ONLY")) { glFinish();
    if (getenv("X_COUNT")) { std::vector<float> d(options.shadow_map_size * options.shadow_map_size); glBindTexture(GL_TEXTURE_2D, shadow_texture); glGetTexImage(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT, GL_FLOAT, d.data()); size_t c = 0; for (float x : d) c += x < 1.0f; fprintf(stderr, "covered %zu of %zu\n", c, d.size()); GLuint q; glGenQueries(1,&q); glBeginQuery(GL_SAMPLES_PASSED, q); glDepthFunc(GL_ALWAYS); DrawCasters(shadow_fbo, false); glDepthFunc(GL_LESS); glEndQuery(GL_SAMPLES_PASSED); GLuint r=0; glGetQueryObjectuiv(q, GL_QUERY_RESULT, &r); fprintf(stderr, "fragments %u\n", r); }
    return output; }

  const Target& target = TargetFor(w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, target.fbo);
  // Attachments not asked for are switched off, so llvmpipe skips their writes.
  const GLenum draw_buffers[2] = {request.rgb ? GLenum{GL_COLOR_ATTACHMENT0} : GLenum{GL_NONE},
                                  request.segmentation ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE}};
  glDrawBuffers(2, draw_buffers);
  glViewport(0, 0, w, h);
  if (request.rgb) glClearBufferfv(GL_COLOR, 0, robot_only ? kBlack : kSkyColour);
  if (request.segmentation) {
    const GLuint zero[4] = {0, 0, 0, 0};
    glClearBufferuiv(GL_COLOR, 1, zero);
  }
  const float one = 1.0f;
  glClearBufferfv(GL_DEPTH, 0, &one);

  const Eigen::Matrix4d view_projection = ProjectionFromCamera(camera) * X_WC.inverse().matrix();
  const Eigen::Matrix4f view_projection_f = view_projection.cast<float>();
  const Eigen::Vector3d to_viewer = -X_WC.linear().col(2).normalized();
  const Eigen::Vector3f key_half = (ToLight(kKeyLightDirection) + to_viewer).normalized().cast<float>();
  const Eigen::Vector3f fill_half = (ToLight(kFillLightDirection) + to_viewer).normalized().cast<float>();
  const Eigen::Matrix4f light_matrix_f = light_matrix.cast<float>();
  int bound_program = -1;
  for (const DrawGroup& group : groups) {
    const GLsizei count = robot_only ? group.robot_count : group.count;
    if (count == 0) continue;
    const int textured = group.texture >= 0 ? 1 : 0;
    const LitProgram& program = lit[textured][shadows ? 1 : 0];
    if (bound_program != textured) {
      glUseProgram(program.id);
      glUniformMatrix4fv(program.view_projection, 1, GL_FALSE, view_projection_f.data());
      glUniform3fv(program.key_half, 1, key_half.data());
      glUniform3fv(program.fill_half, 1, fill_half.data());
      if (shadows) {
        glUniformMatrix4fv(program.light_matrix, 1, GL_FALSE, light_matrix_f.data());
        glUniform1f(program.normal_offset, normal_offset_m);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, shadow_texture);
        glActiveTexture(GL_TEXTURE0);
      }
      bound_program = textured;
    }
    if (textured) glBindTexture(GL_TEXTURE_2D, textures[group.texture]);
    const MeshRange& mesh = meshes[group.mesh];
    glDrawElementsInstancedBaseVertexBaseInstance(
        GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT,
        reinterpret_cast<const void*>(static_cast<std::uintptr_t>(mesh.first_index) * sizeof(std::uint32_t)),
        count, mesh.base_vertex, group.first_instance);
  }

  const auto pixels = static_cast<std::size_t>(w) * h;
  if (request.rgb) {
    rgba_scratch.resize(pixels * 4);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba_scratch.data());
    output.rgb.width = w;
    output.rgb.height = h;
    output.rgb.data.resize(pixels * 3);
    for (int row = 0; row < h; ++row) {
      const std::uint8_t* src = rgba_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w * 4;
      std::uint8_t* dst = output.rgb.data.data() + static_cast<std::size_t>(row) * w * 3;
      for (int col = 0; col < w; ++col) {
        dst[3 * col + 0] = src[4 * col + 0];
        dst[3 * col + 1] = src[4 * col + 1];
        dst[3 * col + 2] = src[4 * col + 2];
      }
    }
  }
  if (request.segmentation) {
    output.segmentation.width = w;
    output.segmentation.height = h;
    output.segmentation.data.resize(pixels);
    segment_scratch.resize(pixels);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_SHORT, segment_scratch.data());
    for (int row = 0; row < h; ++row) {
      std::memcpy(output.segmentation.data.data() + static_cast<std::size_t>(row) * w,
                  segment_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w, sizeof(std::uint16_t) * w);
    }
  }
  if (request.depth) {
    depth_scratch.resize(pixels);
    glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, depth_scratch.data());
    // Window depth d in [0, 1] -> NDC z = 2d - 1 = A + B / z_C for the
    // projection above, so z_C = B / (z_ndc - A). d = 1 is the cleared value.
    const double n = camera.near_m;
    const double f = camera.far_m;
    const double A = (f + n) / (f - n);
    const double B = -2.0 * f * n / (f - n);
    output.depth.width = w;
    output.depth.height = h;
    output.depth.data.resize(pixels);
    for (int row = 0; row < h; ++row) {
      const float* src = depth_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w;
      float* dst = output.depth.data.data() + static_cast<std::size_t>(row) * w;
      for (int col = 0; col < w; ++col) {
        const float d = src[col];
        dst[col] = d >= 1.0f ? 0.0f : static_cast<float>(B / (2.0 * d - 1.0 - A));
      }
    }
  }
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", error);
    throw std::runtime_error(std::string("renderer: OpenGL error ") + code + " while rendering camera '" +
                             camera.name + "'");
  }
  return output;
}

Renderer::Renderer(const SceneVisuals& visuals, RendererOptions options) {
  // Checked before any GL work: no context is made for a bad scene.
  ValidateScene(visuals);
  if (options.shadows && (options.shadow_map_size < 16 || options.shadow_map_size > 8192)) {
    throw std::invalid_argument("renderer: shadow_map_size " + std::to_string(options.shadow_map_size) +
                                " is out of range; valid: 16..8192");
  }
  impl_ = std::make_unique<Impl>(visuals, options);
}

Renderer::~Renderer() = default;

RenderOutput Renderer::Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                              const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request) {
  return impl_->Render(camera, X_WC, X_WB, request);
}

std::string Renderer::GlRenderer() const { return impl_->gl_renderer; }

std::string Renderer::GlVersion() const { return impl_->gl_version; }

}  // namespace wiser::scenes
