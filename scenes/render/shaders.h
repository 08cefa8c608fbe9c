// GLSL programs of the offscreen renderer and the lighting model they encode.
//
// The lights (ambient, a shadow-casting key light, a fill light) and their
// intensities are constants compiled into the shaders, so the C++ side (half
// vectors, shadow-map fitting) and GLSL cannot disagree. Internal to
// wiser_render; the functions need the Renderer's GL context to be current and
// throw std::runtime_error with the driver's log if a program fails to build.
#pragma once

#include <GL/gl.h>

#include <Eigen/Core>

namespace wiser::scenes::render {

// Directions the lights travel in, world frame (z up).
inline constexpr double kKeyLightDirection[3] = {1, 1, -1};  // casts shadows
inline constexpr double kFillLightDirection[3] = {0, 0, -1};

// Unit vector from a surface towards a light travelling along `direction`.
Eigen::Vector3d ToLight(const double (&direction)[3]);

// Vertex attribute locations shared by all programs. Per vertex: position,
// normal, texture coordinates of the unit mesh. Per instance (one shape):
// the rows of its 3x4 world-from-mesh matrix, the columns of its 3x3 normal
// matrix, its RGB colour and its segment id (an unsigned integer attribute).
enum Attribute : GLuint {
  kPositionAttribute = 0,
  kNormalAttribute = 1,
  kUvAttribute = 2,
  kModelRowAttribute = 3,      // 3, 4, 5
  kNormalColumnAttribute = 6,  // 6, 7, 8
  kColourAttribute = 9,
  kSegmentAttribute = 10,
};

// Texture units the lit programs sample.
inline constexpr GLint kPictureTextureUnit = 0;
inline constexpr GLint kShadowTextureUnit = 1;

// The colour pass: writes lit colour to draw buffer 0 and the segment id to
// draw buffer 1. Uniforms: mat4 u_view_projection (world -> clip), vec3
// u_key_half and u_fill_half (Blinn-Phong half vectors, world); with
// `shadows` also mat4 u_light_matrix (world -> shadow map [0, 1]^3) and float
// u_normal_offset (metres). `textured` programs light a picture (see
// TEXTURE_* in shaders.cc) instead of the instance colour.
GLuint BuildLitProgram(bool textured, bool shadows);

// The shadow-map pass, depth only. Uniform: mat4 u_light_clip (world -> the
// key light's clip space).
GLuint BuildShadowProgram();

}  // namespace wiser::scenes::render
