// OpenGL 3.3 core drawing of the viewport: a ground grid, and skeletons as bones (elongated
// octahedra) with joints (small cubes), lit by one fixed light so each color keeps its hue.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocapdb/runtime/status.h"
#include "scene.h"

namespace mocapdb::sample {

// Orbits a target point: mouse drag turns it, the wheel zooms.
struct OrbitCamera {
  Eigen::Vector3f target = Eigen::Vector3f::Zero();
  float yaw = 0.6f, pitch = 0.35f;  // radians
  float distance = 5.0f;
  float fov_y = 0.785f;  // 45 degrees

  // Looks at the box's centre from far enough to see all of it.
  void Frame(const Eigen::AlignedBox3f& box);
  void Orbit(float dx_pixels, float dy_pixels);
  void Zoom(float wheel_steps);
  Eigen::Matrix4f ViewProjection(float aspect, float near_plane, float far_plane) const;
  Eigen::Vector3f Eye() const;
};

class Renderer {
 public:
  Renderer() = default;
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Compiles the shader and creates the buffers (a current GL 3.3 context is needed).
  runtime::Status Init();
  // Draws into the viewport rectangle (pixels, origin bottom-left); `ground` sizes the grid.
  void Draw(const OrbitCamera& camera, std::span<const Pose> poses,
            const Eigen::AlignedBox3f& ground, int x, int y, int width, int height);

 private:
  struct Vertex {
    float position[3];
    float normal[3];
    float color[3];
  };
  void AddTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                   const Color& color);
  void AddBone(const Eigen::Vector3f& head, const Eigen::Vector3f& tail, float radius,
               const Color& color);
  void AddJoint(const Eigen::Vector3f& centre, float half, const Color& color);
  void AddGrid(const Eigen::AlignedBox3f& ground);
  void Submit(const std::vector<Vertex>& vertices, unsigned mode, bool lit);

  unsigned program_ = 0, vao_ = 0, vbo_ = 0;
  int view_projection_ = -1, lit_ = -1;
  std::vector<Vertex> triangles_, lines_;
  std::vector<uint8_t> attached_;  // joints with a bone, per pose
};

// Reads the current framebuffer (the back buffer, before the swap) and writes it as PNG.
runtime::Status WriteFramebufferPng(const std::string& path, int width, int height);

}  // namespace mocapdb::sample
