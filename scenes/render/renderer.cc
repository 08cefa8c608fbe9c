// Offscreen renderer (see renderer.h) on one OSMesa/llvmpipe context.
//
// Layout, and why: llvmpipe pays a large fixed cost per draw call, per state
// change and per triangle, so
// - all unit meshes live in one vertex/index buffer uploaded at construction;
//   per frame only the per-shape instance data (model and normal matrices,
//   colour, segment id) is streamed;
// - shapes are sorted once into groups of equal (mesh, texture), each drawn by
//   one instanced call: a frame of the WISER scene is about ten draws. Robot
//   shapes come first in each group, so the robot-only mode draws prefixes;
// - shapes wholly outside a camera's view are left out of its draws (the
//   wrist camera sees few of the scene's shapes, and llvmpipe transforms and
//   sets up every triangle of a draw before clipping it);
// - colour and segment id are written in the same pass to two attachments of
//   a framebuffer object (one per image size); depth is linearised from the
//   depth buffer on readback; only requested outputs are written and read;
// - the key light's shadow map is reused while the poses do not change, and
//   otherwise redrawn from a cached map of the bodies that stay still plus the
//   moving ones (see RenderShadowMap).
// Shape colours are opaque: alpha is ignored.
#include "scenes/render/renderer.h"

// osmesa.h includes GL/gl.h, which includes glext.h: with GL_GLEXT_PROTOTYPES
// it declares the core-profile entry points that libOSMesa itself exports, so
// no loader is needed.
#include <GL/osmesa.h>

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
#include "scenes/render/shaders.h"

namespace wiser::scenes {
namespace {

using render::Mesh;
using render::MeshVertex;

// Backgrounds: a neutral light grey-blue sky for full renders, black for
// robot-only renders.
constexpr float kSkyColour[4] = {0.78f, 0.81f, 0.86f, 1.0f};
constexpr float kBlack[4] = {0.0f, 0.0f, 0.0f, 1.0f};

// Shadow-map offsets against self-shadowing ("acne"): receivers look the map
// up from a point pushed along their normal by this many texels, and the
// shadow pass adds a slope-scaled polygon offset.
constexpr float kShadowNormalOffsetTexels = 1.5f;
constexpr float kShadowSlopeOffset = 1.5f;
constexpr float kShadowConstantOffset = 4.0f;
// The light volume is padded by the margin and snapped outwards to the grid.
constexpr double kLightVolumeMargin_m = 1e-3;
constexpr double kLightVolumeGrid_m = 0.05;

// Indices of the fixed meshes in the shared buffers; capsules follow.
enum FixedMesh { kBoxMesh = 0, kCylinderMesh = 1, kSphereMesh = 2, kPlaneMesh = 3 };

// Per-shape data streamed each frame: one instance of the attributes in
// render::Attribute.
struct InstanceGpu {
  float model[12];        // rows of the 3x4 world-from-unit-mesh matrix
  float normal[9];        // columns of the 3x3 normal matrix (inverse transpose)
  float colour[3];        // RGB in [0, 1]
  std::uint32_t segment;  // segment id of the owning body
};
static_assert(sizeof(InstanceGpu) == 100, "the attribute pointers assume this layout");

const char* ShapeName(ShapeType type) {
  switch (type) {
    case ShapeType::kBox:
      return "box";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kCapsule:
      return "capsule";
    case ShapeType::kPlane:
      return "plane";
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

// Checks what the renderer needs of the scene and the options, before any GL
// work; throws std::invalid_argument naming the first bad value.
void ValidateScene(const SceneVisuals& visuals, const RendererOptions& options) {
  if (options.shadows && (options.shadow_map_size < 16 || options.shadow_map_size > 8192)) {
    throw std::invalid_argument("renderer: shadow_map_size " +
                                std::to_string(options.shadow_map_size) +
                                " is out of range; valid: 16..8192");
  }
  for (std::size_t t = 0; t < visuals.textures.size(); ++t) {
    const ImageRgb8& image = visuals.textures[t];
    if (image.width <= 0 || image.height <= 0 ||
        image.data.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
      throw std::invalid_argument("renderer: texture " + std::to_string(t) +
                                  " is empty or malformed (" + std::to_string(image.width) + "x" +
                                  std::to_string(image.height) + ", " +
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
        throw std::invalid_argument("renderer: " + where + " (" + ShapeName(shape.type) +
                                    ") has dims " + FormatVector(d) + "; valid: " + valid);
      }
      if (geometry.texture == -1) continue;
      if (geometry.texture < -1 || geometry.texture >= static_cast<int>(visuals.textures.size())) {
        throw std::invalid_argument("renderer: " + where + " has texture index " +
                                    std::to_string(geometry.texture) + "; valid: -1 (none) or 0.." +
                                    std::to_string(static_cast<int>(visuals.textures.size()) - 1) +
                                    " (the scene has " + std::to_string(visuals.textures.size()) +
                                    " textures)");
      }
      if (shape.type != ShapeType::kPlane) {
        throw std::invalid_argument("renderer: " + where + " is a " + ShapeName(shape.type) +
                                    " with texture " + std::to_string(geometry.texture) +
                                    "; only planes can be textured");
      }
    }
  }
}

// OpenCV camera frame C -> clip space for the pinhole intrinsics: a point p_C
// lands at image coordinates u = fx x/z + cx (rightwards) and v = fy y/z + cy
// (downwards from the top edge), where pixel (col, row) covers
// [col, col + 1) x [row, row + 1), so its centre is (col + 0.5, row + 0.5)
// and cx = width / 2 is the image's middle. GL's window y runs bottom-up; the
// readback flips the rows.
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

bool SamePoses(const std::vector<Eigen::Isometry3d>& a, const std::vector<Eigen::Isometry3d>& b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(),
                    [](const auto& x, const auto& y) { return x.matrix() == y.matrix(); });
}

// Rotation from world to the key light's frame L, whose z axis points towards
// the light (the light looks along -z_L).
Eigen::Matrix3d KeyLightRotation() {
  const Eigen::Vector3d z_L = render::ToLight(render::kKeyLightDirection);
  Eigen::Vector3d x_L = Eigen::Vector3d::UnitZ().cross(z_L);
  if (x_L.norm() < 1e-6) x_L = Eigen::Vector3d::UnitX();  // light straight from above or below
  x_L.normalize();
  Eigen::Matrix3d R_LW;
  R_LW.row(0) = x_L;
  R_LW.row(1) = z_L.cross(x_L);
  R_LW.row(2) = z_L;
  return R_LW;
}

std::string GlString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s == nullptr ? std::string() : std::string(s);
}

// An OSMesa context, destroyed (with all its GL objects) with this object.
class Context {
 public:
  Context() {
    // At these image sizes llvmpipe is fastest rasterizing on the calling
    // thread (0): handing each frame to a rasterizer thread costs more than it
    // saves on this 2-core VM (bench sim: 15-40 % per frame), and workers are
    // already one per core. The driver reads the variable when the first
    // context is made; a value the user set wins.
    setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
    // Mesa 22's OSMesa crashes (instead of failing) when GALLIUM_DRIVER names
    // a driver it does not have: refuse such a value before asking for a
    // context.
    if (const char* driver = std::getenv("GALLIUM_DRIVER"); driver != nullptr) {
      const std::string name(driver);
      if (name != "llvmpipe" && name != "softpipe") {
        throw std::runtime_error("renderer: GALLIUM_DRIVER='" + name +
                                 "' is not a driver OSMesa provides; valid: llvmpipe (fast), "
                                 "softpipe, or unset");
      }
    }
    const int attributes[] = {OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              0,
                              OSMESA_STENCIL_BITS,
                              0,
                              OSMESA_ACCUM_BITS,
                              0,
                              OSMESA_PROFILE,
                              OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              3,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              3,
                              0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (context_ == nullptr) context_ = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
    if (context_ == nullptr) {
      throw std::runtime_error(
          "renderer: could not create an OSMesa context (OSMesaCreateContextAttribs with an OpenGL "
          "3.3 core "
          "profile and OSMesaCreateContextExt both failed); the renderer needs Mesa's OSMesa with "
          "the "
          "llvmpipe driver (Debian: libosmesa6)");
    }
    if (!OSMesaMakeCurrent(context_, placeholder_.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      OSMesaDestroyContext(context_);
      throw std::runtime_error(
          "renderer: OSMesaMakeCurrent failed; the renderer needs Mesa's OSMesa (llvmpipe)");
    }
  }
  ~Context() {
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Drawing goes to framebuffer objects only; the context's own buffer is the
  // 1x1 placeholder OSMesa needs to make it current.
  void MakeCurrent() {
    if (OSMesaGetCurrentContext() == context_) return;
    if (!OSMesaMakeCurrent(context_, placeholder_.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throw std::runtime_error(
          "renderer: OSMesaMakeCurrent failed; the renderer needs Mesa's OSMesa (llvmpipe)");
    }
  }

 private:
  OSMesaContext context_ = nullptr;
  std::array<std::uint8_t, 4> placeholder_{};
};

}  // namespace

struct Renderer::Impl {
  // One shape of the scene, in draw order.
  struct Instance {
    int body = 0;
    Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
    Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // unit mesh -> shape
    Eigen::Vector3d mesh_extent =
        Eigen::Vector3d::Ones();  // half extents of the unit mesh's bounding box
    int mesh = 0;
    int texture = -1;
    bool is_robot = false;
    Eigen::Vector3f colour = Eigen::Vector3f::Zero();
    std::uint16_t segment_id = 0;
  };
  // Where a mesh lives in the shared vertex and index buffers.
  struct MeshRange {
    GLint base_vertex = 0;
    GLsizei first_index = 0;
    GLsizei index_count = 0;
  };
  // A run of instances with the same mesh and texture, drawn by one call. The
  // first robot_count instances are robot shapes.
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
  // Box in the key light's frame that the shadow map covers.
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
  void BuildTextures(const SceneVisuals& visuals);
  void BuildPrograms();
  void BuildShadowMaps();
  void UploadInstances(const std::vector<Eigen::Isometry3d>& X_WB);
  LightVolume FitLightVolume(const std::vector<Eigen::Isometry3d>& X_WB) const;
  void DrawCasters(GLuint fbo, bool base);
  void RenderShadowMap(const std::vector<Eigen::Isometry3d>& X_WB);
  void CullToView(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                  const std::vector<Eigen::Isometry3d>& X_WB, bool robot_only);
  Target& TargetFor(int width, int height);
  void Validate(const CameraSpec& camera, const std::vector<Eigen::Isometry3d>& X_WB) const;
  void Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
              const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request,
              const RenderTargets& targets);

  RendererOptions options;
  std::size_t body_count = 0;
  Context context;  // owns every GL name below
  std::string gl_renderer;
  std::string gl_version;
  GLint max_image_size = 0;

  // Geometry: meshes by index, each with a coarser twin for the shadow pass.
  GLuint vao = 0;
  GLuint vertex_buffer = 0;
  GLuint index_buffer = 0;
  GLuint instance_buffer = 0;  // the frame's instances, then the shadow pass's
  std::vector<MeshRange> meshes;
  std::vector<MeshRange> shadow_meshes;
  std::vector<Instance> instances;
  std::vector<DrawGroup> groups;
  std::vector<GLuint> textures;
  std::vector<InstanceGpu> instance_data;  // this frame's, same order as instances

  LitProgram lit[2][2];  // [textured][shadows]
  GLuint shadow_program = 0;
  GLint shadow_light_clip = -1;

  // Key-light shadow map: shadow_* is what the lit pass samples, base_* holds
  // the casters that were still when it was drawn (see RenderShadowMap).
  GLuint shadow_texture = 0;
  GLuint shadow_fbo = 0;
  GLuint base_texture = 0;
  GLuint base_fbo = 0;
  Eigen::Matrix4d light_matrix = Eigen::Matrix4d::Identity();  // world -> map [0, 1]^3
  Eigen::Matrix4f light_clip = Eigen::Matrix4f::Identity();    // world -> light clip space
  float normal_offset_m = 0;
  std::vector<Eigen::Isometry3d> shadow_poses;  // poses the current map shows
  bool shadow_valid = false;
  LightVolume base_volume;
  std::vector<Eigen::Isometry3d> base_poses;  // poses the base map was drawn with
  std::vector<char> in_base;                  // per body: drawn into the base map
  bool base_valid = false;
  std::vector<InstanceGpu> caster_data;   // scratch for DrawCasters
  std::vector<DrawGroup> caster_draws;    // scratch for DrawCasters
  std::vector<InstanceGpu> visible_data;  // scratch for CullToView
  std::vector<DrawGroup> visible_draws;   // scratch for CullToView

  std::map<std::pair<int, int>, Target> targets;  // by (width, height)
  std::vector<std::uint8_t> rgba_scratch;
  std::vector<float> depth_scratch;
  std::vector<std::uint16_t> segment_scratch;
};

Renderer::Impl::Impl(const SceneVisuals& visuals, RendererOptions options_in)
    : options(options_in), body_count(visuals.bodies.size()) {
  gl_renderer = GlString(GL_RENDERER);
  gl_version = GlString(GL_VERSION);
  int major = 0;
  int minor = 0;
  if (std::sscanf(gl_version.c_str(), "%d.%d", &major, &minor) != 2 || major * 10 + minor < 43) {
    throw std::runtime_error(
        "renderer: OpenGL 4.3 or newer is needed (instanced draws with a base instance, "
        "image copies); the OSMesa context reports '" +
        gl_version + "' (" + gl_renderer + ")");
  }
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_image_size);
  BuildGeometry(visuals);
  BuildTextures(visuals);
  BuildPrograms();
  if (options.shadows) BuildShadowMaps();

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);  // every mesh winds counter-clockwise seen from outside
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", error);
    throw std::runtime_error(std::string("renderer: OpenGL error ") + code + " while setting up (" +
                             gl_renderer + ", " + gl_version + ")");
  }
}

void Renderer::Impl::BuildGeometry(const SceneVisuals& visuals) {
  std::vector<Mesh> mesh_list = {render::UnitBox(), render::UnitCylinder(), render::UnitSphere(),
                                 render::UnitPlane()};
  std::vector<Mesh> shadow_mesh_list = {
      render::UnitBox(), render::UnitCylinder(render::kShadowRoundSlices),
      render::UnitSphere(render::kShadowRoundSlices, render::kShadowSphereStacks),
      render::UnitPlane()};
  std::vector<Eigen::Vector3d> extents = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 0}};
  std::map<double, int> capsule_meshes;  // half length / radius -> mesh index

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
          instance.scale = Eigen::Vector3d::Constant(d.x());
          break;
        case ShapeType::kCapsule: {
          // The unit capsule's shape depends on this ratio: one mesh each.
          const double ratio = d.y() / d.x();
          auto [it, inserted] =
              capsule_meshes.try_emplace(ratio, static_cast<int>(mesh_list.size()));
          if (inserted) {
            mesh_list.push_back(render::UnitCapsule(ratio));
            shadow_mesh_list.push_back(
                render::UnitCapsule(ratio, render::kShadowRoundSlices, render::kShadowCapStacks));
            extents.emplace_back(1, 1, 1 + ratio);
          }
          instance.mesh = it->second;
          instance.scale = Eigen::Vector3d::Constant(d.x());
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

  // Draw order. llvmpipe skips shading where the depth test fails, so small
  // (mostly near, occluding) shapes go first and large receivers such as the
  // table last: groups by their largest shape, ascending; within a group robot
  // shapes first (the robot-only mode draws that prefix), then by size. Ties
  // keep scene order, so the order is a fixed function of the scene.
  auto size = [](const Instance& instance) {
    return instance.scale.cwiseProduct(instance.mesh_extent).norm();
  };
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
    if (groups.empty() || groups.back().mesh != instance.mesh ||
        groups.back().texture != instance.texture) {
      groups.push_back(DrawGroup{instance.mesh, instance.texture, static_cast<GLuint>(i), 0, 0});
    }
    ++groups.back().count;
    if (instance.is_robot) ++groups.back().robot_count;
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
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(MeshVertex)),
               vertices.data(), GL_STATIC_DRAW);
  auto vertex_attribute = [](GLuint location, GLint components, std::size_t offset) {
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, sizeof(MeshVertex),
                          reinterpret_cast<const void*>(offset));
  };
  vertex_attribute(render::kPositionAttribute, 3, offsetof(MeshVertex, position));
  vertex_attribute(render::kNormalAttribute, 3, offsetof(MeshVertex, normal));
  vertex_attribute(render::kUvAttribute, 2, offsetof(MeshVertex, uv));
  glGenBuffers(1, &index_buffer);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer);  // recorded in the VAO
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data(),
               GL_STATIC_DRAW);

  // Room for the frame's instances, the shadow pass's compacted copies and
  // the camera's visible ones (CullToView).
  instance_data.resize(instances.size());
  glGenBuffers(1, &instance_buffer);
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  glBufferData(
      GL_ARRAY_BUFFER,
      static_cast<GLsizeiptr>(std::max<std::size_t>(3 * instances.size(), 1) * sizeof(InstanceGpu)),
      nullptr, GL_STREAM_DRAW);
  auto instance_attribute = [](GLuint location, GLint components, std::size_t offset) {
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, sizeof(InstanceGpu),
                          reinterpret_cast<const void*>(offset));
    glVertexAttribDivisor(location, 1);
  };
  for (GLuint k = 0; k < 3; ++k) {
    instance_attribute(render::kModelRowAttribute + k, 4,
                       offsetof(InstanceGpu, model) + 4 * sizeof(float) * k);
    instance_attribute(render::kNormalColumnAttribute + k, 3,
                       offsetof(InstanceGpu, normal) + 3 * sizeof(float) * k);
  }
  instance_attribute(render::kColourAttribute, 3, offsetof(InstanceGpu, colour));
  glEnableVertexAttribArray(render::kSegmentAttribute);
  glVertexAttribIPointer(render::kSegmentAttribute, 1, GL_UNSIGNED_INT, sizeof(InstanceGpu),
                         reinterpret_cast<const void*>(offsetof(InstanceGpu, segment)));
  glVertexAttribDivisor(render::kSegmentAttribute, 1);
}

void Renderer::Impl::BuildTextures(const SceneVisuals& visuals) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  // Pictures: the top row, first in memory, lands at t = 0, which the plane
  // maps to its +y edge (see UnitPlane). Trilinear mipmaps keep them legible
  // when small.
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glActiveTexture(GL_TEXTURE0 + render::kPictureTextureUnit);
  for (std::size_t t = 0; t < visuals.textures.size(); ++t) {
    const ImageRgb8& image = visuals.textures[t];
    if (image.width > max_size || image.height > max_size) {
      throw std::invalid_argument("renderer: texture " + std::to_string(t) + " is " +
                                  std::to_string(image.width) + "x" + std::to_string(image.height) +
                                  "; valid: at most " + std::to_string(max_size) + " per side");
    }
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
      p.id = render::BuildLitProgram(textured != 0, shadows != 0);
      p.view_projection = glGetUniformLocation(p.id, "u_view_projection");
      p.key_half = glGetUniformLocation(p.id, "u_key_half");
      p.fill_half = glGetUniformLocation(p.id, "u_fill_half");
      p.light_matrix = glGetUniformLocation(p.id, "u_light_matrix");
      p.normal_offset = glGetUniformLocation(p.id, "u_normal_offset");
    }
  }
  shadow_program = render::BuildShadowProgram();
  shadow_light_clip = glGetUniformLocation(shadow_program, "u_light_clip");
}

void Renderer::Impl::BuildShadowMaps() {
  const int size = options.shadow_map_size;
  auto make_map = [size](GLuint& texture, GLuint& fbo) {
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, size, size, 0, GL_DEPTH_COMPONENT,
                 GL_FLOAT, nullptr);
    // Linear filtering with comparison: 2x2 percentage-closer filtering.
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
      throw std::runtime_error("renderer: the " + std::to_string(size) + "x" +
                               std::to_string(size) + " shadow-map framebuffer is incomplete");
    }
  };
  glActiveTexture(GL_TEXTURE0 + render::kShadowTextureUnit);
  make_map(base_texture, base_fbo);
  make_map(shadow_texture, shadow_fbo);  // stays bound to its unit for good
  glActiveTexture(GL_TEXTURE0 + render::kPictureTextureUnit);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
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
  glBufferSubData(GL_ARRAY_BUFFER, 0,
                  static_cast<GLsizeiptr>(instance_data.size() * sizeof(InstanceGpu)),
                  instance_data.data());
}

Renderer::Impl::LightVolume Renderer::Impl::FitLightVolume(
    const std::vector<Eigen::Isometry3d>& X_WB) const {
  // Planes (table tops, cards, floors) receive shadows but cast none. The
  // volume bounds the other shapes, which covers every shadow they cast, so a
  // large floor does not dilute the map; receivers outside it read as lit.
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
  // volume and the base map stays usable; still a function of the poses only.
  volume.lo = ((volume.lo.array() - kLightVolumeMargin_m) / kLightVolumeGrid_m).floor() *
              kLightVolumeGrid_m;
  volume.hi =
      ((volume.hi.array() + kLightVolumeMargin_m) / kLightVolumeGrid_m).ceil() * kLightVolumeGrid_m;
  return volume;
}

void Renderer::Impl::DrawCasters(GLuint fbo, bool base) {
  // The casters in (base) or out of (!base) the base map, compacted per mesh
  // behind the frame's own instances in the instance buffer.
  caster_data.clear();
  caster_draws.clear();
  for (const DrawGroup& group : groups) {
    if (group.mesh == kPlaneMesh) continue;
    const std::size_t first = caster_data.size();
    for (GLuint i = group.first_instance;
         i < group.first_instance + static_cast<GLuint>(group.count); ++i) {
      if ((in_base[instances[i].body] != 0) == base) caster_data.push_back(instance_data[i]);
    }
    if (caster_data.size() > first) {
      caster_draws.push_back(DrawGroup{group.mesh, -1,
                                       static_cast<GLuint>(instances.size() + first),
                                       static_cast<GLsizei>(caster_data.size() - first), 0});
    }
  }
  if (caster_draws.empty()) return;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, options.shadow_map_size, options.shadow_map_size);
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(instances.size() * sizeof(InstanceGpu)),
                  static_cast<GLsizeiptr>(caster_data.size() * sizeof(InstanceGpu)),
                  caster_data.data());
  glUseProgram(shadow_program);
  glUniformMatrix4fv(shadow_light_clip, 1, GL_FALSE, light_clip.data());
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(kShadowSlopeOffset, kShadowConstantOffset);
  for (const DrawGroup& draw : caster_draws) {
    const MeshRange& mesh = shadow_meshes[draw.mesh];
    glDrawElementsInstancedBaseVertexBaseInstance(
        GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT,
        reinterpret_cast<const void*>(static_cast<std::uintptr_t>(mesh.first_index) *
                                      sizeof(std::uint32_t)),
        draw.count, mesh.base_vertex, draw.first_instance);
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
}

void Renderer::Impl::RenderShadowMap(const std::vector<Eigen::Isometry3d>& X_WB) {
  // Several cameras usually render one state: the map is kept while the
  // poses stay bitwise the same.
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
  normal_offset_m = static_cast<float>(kShadowNormalOffsetTexels *
                                       std::max(extent.x(), extent.y()) / options.shadow_map_size);

  // Filling the large still casters (the table) into the map costs more than
  // the rest of a frame, and most of the scene rests while the robot moves.
  // So the map is a copy of a base map of the casters that were still when it
  // was drawn, plus the other casters drawn on top. The depth test keeps the
  // nearest depth whatever the split and the copy is exact, so the map equals
  // one drawn from scratch: the frame depends on the current poses only.
  bool base_usable = base_valid && volume == base_volume;
  for (std::size_t b = 0; base_usable && b < body_count; ++b) {
    base_usable = !in_base[b] || X_WB[b].matrix() == base_poses[b].matrix();
  }
  if (!base_usable) {
    // Bodies that kept their pose since the previous map are presumed still.
    for (std::size_t b = 0; b < body_count; ++b) {
      in_base[b] = !shadow_valid || X_WB[b].matrix() == shadow_poses[b].matrix();
    }
    glBindFramebuffer(GL_FRAMEBUFFER, base_fbo);
    const float one = 1.0f;
    glClearBufferfv(GL_DEPTH, 0, &one);
    DrawCasters(base_fbo, /*base=*/true);
    base_poses = X_WB;
    base_volume = volume;
    base_valid = true;
  }
  const int size = options.shadow_map_size;
  glCopyImageSubData(base_texture, GL_TEXTURE_2D, 0, 0, 0, 0, shadow_texture, GL_TEXTURE_2D, 0, 0,
                     0, 0, size, size, 1);
  DrawCasters(shadow_fbo, /*base=*/false);
  shadow_poses = X_WB;
  shadow_valid = true;
}

void Renderer::Impl::CullToView(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                                const std::vector<Eigen::Isometry3d>& X_WB, bool robot_only) {
  // The view volume's planes in the camera frame C, inward unit normals n
  // with n . p >= offset inside: image columns u = fx x / z + cx in [0, w],
  // rows v = fy y / z + cy in [0, h], depth z in [near, far].
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
  const double w = camera.width, h = camera.height;
  const std::array<Eigen::Vector3d, 6> normals = {Eigen::Vector3d(fx, 0, cx).normalized(),
                                                  Eigen::Vector3d(-fx, 0, w - cx).normalized(),
                                                  Eigen::Vector3d(0, fy, cy).normalized(),
                                                  Eigen::Vector3d(0, -fy, h - cy).normalized(),
                                                  Eigen::Vector3d(0, 0, 1),
                                                  Eigen::Vector3d(0, 0, -1)};
  const std::array<double, 6> offsets = {0, 0, 0, 0, camera.near_m, -camera.far_m};
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  // A shape lies in the sphere about its frame's origin through the corners
  // of its bounding box; it is left out only when that sphere, grown by a
  // millimetre and a thousandth against rounding, is wholly outside a plane.
  const auto visible = [&](const Instance& instance) {
    const Eigen::Vector3d p_C = X_CW * (X_WB[instance.body] * instance.X_BS).translation();
    const double r = instance.scale.cwiseProduct(instance.mesh_extent).norm() * 1.001 + 1e-3;
    for (std::size_t k = 0; k < normals.size(); ++k) {
      if (normals[k].dot(p_C) - offsets[k] < -r) return false;
    }
    return true;
  };
  visible_data.clear();
  visible_draws.clear();
  bool all = true;
  for (const DrawGroup& group : groups) {
    const GLsizei count = robot_only ? group.robot_count : group.count;
    const std::size_t first = visible_data.size();
    for (GLuint i = group.first_instance; i < group.first_instance + static_cast<GLuint>(count);
         ++i) {
      if (visible(instances[i])) {
        visible_data.push_back(instance_data[i]);
      } else {
        all = false;
      }
    }
    // In their draw order: among equally near surfaces the first drawn wins.
    visible_draws.push_back(DrawGroup{group.mesh, group.texture,
                                      static_cast<GLuint>(2 * instances.size() + first),
                                      static_cast<GLsizei>(visible_data.size() - first), 0});
  }
  if (all) {
    // Nothing to leave out: the frame's instances as uploaded.
    for (std::size_t g = 0; g < groups.size(); ++g) {
      visible_draws[g].first_instance = groups[g].first_instance;
    }
    return;
  }
  glBindBuffer(GL_ARRAY_BUFFER, instance_buffer);
  glBufferSubData(
      GL_ARRAY_BUFFER, static_cast<GLintptr>(2 * instances.size() * sizeof(InstanceGpu)),
      static_cast<GLsizeiptr>(visible_data.size() * sizeof(InstanceGpu)), visible_data.data());
}

Renderer::Impl::Target& Renderer::Impl::TargetFor(int width, int height) {
  auto [it, inserted] = targets.try_emplace({width, height});
  Target& t = it->second;
  if (!inserted) return t;
  glGenFramebuffers(1, &t.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  auto attach = [width, height](GLuint& buffer, GLenum format, GLenum attachment) {
    glGenRenderbuffers(1, &buffer);
    glBindRenderbuffer(GL_RENDERBUFFER, buffer);
    glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, buffer);
  };
  attach(t.colour, GL_RGBA8, GL_COLOR_ATTACHMENT0);
  attach(t.segment, GL_R16UI, GL_COLOR_ATTACHMENT1);
  attach(t.depth, GL_DEPTH_COMPONENT32F, GL_DEPTH_ATTACHMENT);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    targets.erase(it);
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", status);
    throw std::runtime_error("renderer: the " + std::to_string(width) + "x" +
                             std::to_string(height) + " framebuffer is incomplete (status " + code +
                             ")");
  }
  return t;
}

void Renderer::Impl::Validate(const CameraSpec& camera,
                              const std::vector<Eigen::Isometry3d>& X_WB) const {
  if (X_WB.size() != body_count) {
    throw std::invalid_argument("renderer: got " + std::to_string(X_WB.size()) +
                                " body poses, scene has " + std::to_string(body_count) + " bodies");
  }
  const std::string who = "renderer: camera '" + camera.name + "' ";
  const std::string size = std::to_string(camera.width) + "x" + std::to_string(camera.height);
  if (camera.width <= 0 || camera.height <= 0) {
    throw std::invalid_argument(who + "size " + size +
                                " is not positive; valid: width, height > 0");
  }
  if (camera.width > max_image_size || camera.height > max_image_size) {
    throw std::invalid_argument(who + "size " + size + " exceeds the renderer's maximum of " +
                                std::to_string(max_image_size) + " per side");
  }
  if (!(camera.fov_y_deg > 0 && camera.fov_y_deg < 180)) {
    throw std::invalid_argument(who + "fov_y_deg " + std::to_string(camera.fov_y_deg) +
                                " is outside (0, 180)");
  }
  if (!(camera.near_m > 0 && camera.far_m > camera.near_m && std::isfinite(camera.far_m))) {
    throw std::invalid_argument(who + "near_m " + std::to_string(camera.near_m) + " / far_m " +
                                std::to_string(camera.far_m) +
                                " are invalid; valid: 0 < near_m < far_m < inf");
  }
}

void Renderer::Impl::Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                            const std::vector<Eigen::Isometry3d>& X_WB,
                            const RenderRequest& request, const RenderTargets& targets) {
  Validate(camera, X_WB);
  const auto missing = [&](const char* image) {
    throw std::invalid_argument(std::string("renderer: ") + image + " was requested for camera '" +
                                camera.name + "' but RenderTargets has no buffer for it");
  };
  if (request.rgb && targets.rgb == nullptr) missing("rgb");
  if (request.depth && targets.depth == nullptr) missing("depth");
  if (request.segmentation && targets.segmentation == nullptr) missing("segmentation");
  if (!request.rgb && !request.depth && !request.segmentation) return;
  context.MakeCurrent();
  const int w = camera.width;
  const int h = camera.height;
  const bool robot_only = request.mode == RenderMode::kRobotOnly;
  // Shadows change colour only: depth and labels do not need the map.
  const bool shadows = !robot_only && options.shadows && request.rgb;

  glBindVertexArray(vao);
  UploadInstances(X_WB);
  if (shadows) RenderShadowMap(X_WB);

  const Target& target = TargetFor(w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, target.fbo);
  // Attachments not asked for are switched off, so llvmpipe skips their writes.
  const GLenum draw_buffers[2] = {
      request.rgb ? GLenum{GL_COLOR_ATTACHMENT0} : GLenum{GL_NONE},
      request.segmentation ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE}};
  glDrawBuffers(2, draw_buffers);
  glViewport(0, 0, w, h);
  if (request.rgb) glClearBufferfv(GL_COLOR, 0, robot_only ? kBlack : kSkyColour);
  if (request.segmentation) {
    const GLuint background[4] = {0, 0, 0, 0};
    glClearBufferuiv(GL_COLOR, 1, background);
  }
  const float far_depth = 1.0f;
  glClearBufferfv(GL_DEPTH, 0, &far_depth);

  const Eigen::Matrix4f view_projection =
      (ProjectionFromCamera(camera) * X_WC.inverse().matrix()).cast<float>();
  const Eigen::Vector3d to_viewer = -X_WC.linear().col(2).normalized();
  const Eigen::Vector3f key_half =
      (render::ToLight(render::kKeyLightDirection) + to_viewer).normalized().cast<float>();
  const Eigen::Vector3f fill_half =
      (render::ToLight(render::kFillLightDirection) + to_viewer).normalized().cast<float>();
  const Eigen::Matrix4f light_matrix_f = light_matrix.cast<float>();
  CullToView(camera, X_WC, X_WB, robot_only);
  int bound = -1;  // textured flag of the program in use
  for (const DrawGroup& group : visible_draws) {
    const GLsizei count = group.count;
    if (count == 0) continue;
    const int textured = group.texture >= 0 ? 1 : 0;
    if (bound != textured) {
      const LitProgram& program = lit[textured][shadows ? 1 : 0];
      glUseProgram(program.id);
      glUniformMatrix4fv(program.view_projection, 1, GL_FALSE, view_projection.data());
      glUniform3fv(program.key_half, 1, key_half.data());
      glUniform3fv(program.fill_half, 1, fill_half.data());
      if (shadows) {
        glUniformMatrix4fv(program.light_matrix, 1, GL_FALSE, light_matrix_f.data());
        glUniform1f(program.normal_offset, normal_offset_m);
      }
      bound = textured;
    }
    if (textured) glBindTexture(GL_TEXTURE_2D, textures[group.texture]);
    const MeshRange& mesh = meshes[group.mesh];
    glDrawElementsInstancedBaseVertexBaseInstance(
        GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT,
        reinterpret_cast<const void*>(static_cast<std::uintptr_t>(mesh.first_index) *
                                      sizeof(std::uint32_t)),
        count, mesh.base_vertex, group.first_instance);
  }

  // Readback: GL rows run bottom-up, images top-down.
  const auto pixels = static_cast<std::size_t>(w) * h;
  if (request.rgb) {
    rgba_scratch.resize(pixels * 4);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba_scratch.data());
    for (int row = 0; row < h; ++row) {
      const std::uint8_t* src = rgba_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w * 4;
      std::uint8_t* dst = targets.rgb + static_cast<std::size_t>(row) * w * 3;
      for (int col = 0; col < w; ++col) {
        dst[3 * col + 0] = src[4 * col + 0];
        dst[3 * col + 1] = src[4 * col + 1];
        dst[3 * col + 2] = src[4 * col + 2];
      }
    }
  }
  if (request.segmentation) {
    segment_scratch.resize(pixels);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_SHORT, segment_scratch.data());
    for (int row = 0; row < h; ++row) {
      std::memcpy(targets.segmentation + static_cast<std::size_t>(row) * w,
                  segment_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w,
                  sizeof(std::uint16_t) * w);
    }
  }
  if (request.depth) {
    depth_scratch.resize(pixels);
    glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, depth_scratch.data());
    // Window depth d in [0, 1] gives NDC z = 2d - 1 = A + B / z_C for the
    // projection above, so z_C = B / (2d - 1 - A); d = 1 is the cleared value.
    const double n = camera.near_m;
    const double f = camera.far_m;
    const double A = (f + n) / (f - n);
    const double B = -2.0 * f * n / (f - n);
    for (int row = 0; row < h; ++row) {
      const float* src = depth_scratch.data() + static_cast<std::size_t>(h - 1 - row) * w;
      float* dst = targets.depth + static_cast<std::size_t>(row) * w;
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
    throw std::runtime_error(std::string("renderer: OpenGL error ") + code +
                             " while rendering camera '" + camera.name + "'");
  }
}

Renderer::Renderer(const SceneVisuals& visuals, RendererOptions options) {
  ValidateScene(visuals, options);  // no context is made for a bad scene
  impl_ = std::make_unique<Impl>(visuals, options);
}

Renderer::~Renderer() = default;

RenderOutput Renderer::Render(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                              const std::vector<Eigen::Isometry3d>& X_WB,
                              const RenderRequest& request) {
  impl_->Validate(camera, X_WB);  // before sizing buffers by the camera
  RenderOutput output;
  RenderTargets targets;
  const auto pixels = static_cast<std::size_t>(camera.width) * camera.height;
  const auto image = [&](auto& to, std::size_t channels) {
    to.width = camera.width;
    to.height = camera.height;
    to.data.resize(pixels * channels);
    return to.data.data();
  };
  if (request.rgb) targets.rgb = image(output.rgb, 3);
  if (request.depth) targets.depth = image(output.depth, 1);
  if (request.segmentation) targets.segmentation = image(output.segmentation, 1);
  impl_->Render(camera, X_WC, X_WB, request, targets);
  return output;
}

void Renderer::RenderInto(const CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                          const std::vector<Eigen::Isometry3d>& X_WB, const RenderRequest& request,
                          const RenderTargets& targets) {
  impl_->Render(camera, X_WC, X_WB, request, targets);
}

std::string Renderer::GlRenderer() const { return impl_->gl_renderer; }

std::string Renderer::GlVersion() const { return impl_->gl_version; }

}  // namespace wiser::scenes
