#include "renderer.h"

#define GL_GLEXT_PROTOTYPES  // Linux's libGL exports the core 3.3 entry points
#include <GL/glcorearb.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "mocapdb/importers/file_io.h"

namespace mocapdb::sample {

using runtime::Status;

namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 color;
uniform mat4 view_projection;
out vec3 v_normal;
out vec3 v_color;
void main() {
  v_normal = normal;
  v_color = color;
  gl_Position = view_projection * vec4(position, 1.0);
})";

// Two-sided Lambert plus ambient: shading scales the color, so hues stay recognizable.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 v_normal;
in vec3 v_color;
uniform float lit;
out vec4 frag;
void main() {
  float d = abs(dot(normalize(v_normal), normalize(vec3(0.4, 0.8, 0.45))));
  frag = vec4(v_color * mix(1.0, 0.45 + 0.55 * d, lit), 1.0);
})";

Status Compile(GLenum type, const char* source, GLuint* shader) {
  *shader = glCreateShader(type);
  glShaderSource(*shader, 1, &source, nullptr);
  glCompileShader(*shader);
  GLint ok = 0;
  glGetShaderiv(*shader, GL_COMPILE_STATUS, &ok);
  if (ok) return Status::Ok();
  char log[1024] = {};
  glGetShaderInfoLog(*shader, sizeof(log), nullptr, log);
  return Status::Error(std::string("shader compile error: ") + log);
}

// Any unit vector perpendicular to d.
Eigen::Vector3f Perpendicular(const Eigen::Vector3f& d) {
  const Eigen::Vector3f a =
      std::abs(d.y()) < 0.9f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
  return d.cross(a).normalized();
}

}  // namespace

void OrbitCamera::Frame(const Eigen::AlignedBox3f& box) {
  if (box.isEmpty()) return;
  target = box.center();
  const float radius = std::max(0.5f * box.sizes().norm(), 1e-3f);
  distance = 1.05f * radius / std::sin(0.5f * fov_y);
}

void OrbitCamera::Orbit(float dx, float dy) {
  yaw -= dx * 0.008f;
  pitch = std::clamp(pitch + dy * 0.008f, -1.5f, 1.5f);
}

void OrbitCamera::Zoom(float steps) { distance *= std::pow(0.88f, steps); }

Eigen::Vector3f OrbitCamera::Eye() const {
  const Eigen::Vector3f dir(std::cos(pitch) * std::sin(yaw), std::sin(pitch),
                            std::cos(pitch) * std::cos(yaw));
  return target + distance * dir;
}

Eigen::Matrix4f OrbitCamera::ViewProjection(float aspect, float n, float f) const {
  const Eigen::Vector3f eye = Eye();
  const Eigen::Vector3f z = (eye - target).normalized();
  const Eigen::Vector3f x = Eigen::Vector3f::UnitY().cross(z).normalized();
  const Eigen::Vector3f y = z.cross(x);
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  view.block<1, 3>(0, 0) = x.transpose();
  view.block<1, 3>(1, 0) = y.transpose();
  view.block<1, 3>(2, 0) = z.transpose();
  view(0, 3) = -x.dot(eye);
  view(1, 3) = -y.dot(eye);
  view(2, 3) = -z.dot(eye);
  const float t = 1.0f / std::tan(0.5f * fov_y);
  Eigen::Matrix4f proj = Eigen::Matrix4f::Zero();
  proj(0, 0) = t / aspect;
  proj(1, 1) = t;
  proj(2, 2) = (f + n) / (n - f);
  proj(2, 3) = 2.0f * f * n / (n - f);
  proj(3, 2) = -1.0f;
  return proj * view;
}

Renderer::~Renderer() {
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (program_) glDeleteProgram(program_);
}

Status Renderer::Init() {
  GLuint vs = 0, fs = 0;
  Status s = Compile(GL_VERTEX_SHADER, kVertexShader, &vs);
  if (s.ok()) s = Compile(GL_FRAGMENT_SHADER, kFragmentShader, &fs);
  if (s.ok()) {
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) s = Status::Error("shader link error");
  }
  if (vs) glDeleteShader(vs);
  if (fs) glDeleteShader(fs);
  if (!s.ok()) return s;
  view_projection_ = glGetUniformLocation(program_, "view_projection");
  lit_ = glGetUniformLocation(program_, "lit");
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  for (GLuint a = 0; a < 3; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(uintptr_t(a * 3 * sizeof(float))));
  }
  glBindVertexArray(0);
  return Status::Ok();
}

void Renderer::AddTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                           const Eigen::Vector3f& c, const Color& color) {
  const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
  for (const Eigen::Vector3f* p : {&a, &b, &c}) {
    triangles_.push_back(
        {{p->x(), p->y(), p->z()}, {n.x(), n.y(), n.z()}, {color.r, color.g, color.b}});
  }
}

void Renderer::AddBone(const Eigen::Vector3f& head, const Eigen::Vector3f& tail, float radius,
                       const Color& color) {
  const Eigen::Vector3f d = tail - head;
  const float length = d.norm();
  if (length <= 0) return;
  const Eigen::Vector3f axis = d / length;
  const Eigen::Vector3f u = Perpendicular(axis) * radius, v = axis.cross(u);
  const Eigen::Vector3f mid = head + 0.2f * d;
  const Eigen::Vector3f ring[4] = {mid + u, mid + v, mid - u, mid - v};
  for (int i = 0; i < 4; ++i) {
    AddTriangle(head, ring[i], ring[(i + 1) % 4], color);
    AddTriangle(tail, ring[(i + 1) % 4], ring[i], color);
  }
}

void Renderer::AddJoint(const Eigen::Vector3f& c, float h, const Color& color) {
  // An octahedron: six corners on the axes.
  const Eigen::Vector3f corner[6] = {c + Eigen::Vector3f(h, 0, 0), c - Eigen::Vector3f(h, 0, 0),
                                     c + Eigen::Vector3f(0, h, 0), c - Eigen::Vector3f(0, h, 0),
                                     c + Eigen::Vector3f(0, 0, h), c - Eigen::Vector3f(0, 0, h)};
  for (int x = 0; x < 2; ++x)
    for (int y = 2; y < 4; ++y)
      for (int z = 4; z < 6; ++z) AddTriangle(corner[x], corner[y], corner[z], color);
}

void Renderer::AddGrid(const Eigen::AlignedBox3f& ground) {
  if (ground.isEmpty()) return;
  const float extent = std::max(ground.sizes().x(), ground.sizes().z()) * 1.5f;
  // A power of ten as cell size, about 20 cells across.
  const float cell = std::pow(10.0f, std::round(std::log10(std::max(extent / 20.0f, 1e-6f))));
  const int half = std::clamp(int(std::ceil(0.5f * extent / cell)), 1, 200);
  const float cx = std::round(ground.center().x() / cell) * cell;
  const float cz = std::round(ground.center().z() / cell) * cell;
  const float r = float(half) * cell;
  for (int i = -half; i <= half; ++i) {
    const float shade = i == 0 ? 0.55f : 0.36f;
    const float o = float(i) * cell;
    lines_.push_back({{cx + o, 0, cz - r}, {0, 1, 0}, {shade, shade, shade}});
    lines_.push_back({{cx + o, 0, cz + r}, {0, 1, 0}, {shade, shade, shade}});
    lines_.push_back({{cx - r, 0, cz + o}, {0, 1, 0}, {shade, shade, shade}});
    lines_.push_back({{cx + r, 0, cz + o}, {0, 1, 0}, {shade, shade, shade}});
  }
}

void Renderer::Submit(const std::vector<Vertex>& vertices, unsigned mode, bool lit) {
  if (vertices.empty()) return;
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
               GL_STREAM_DRAW);
  glUniform1f(lit_, lit ? 1.0f : 0.0f);
  glDrawArrays(mode, 0, GLsizei(vertices.size()));
}

void Renderer::Draw(const OrbitCamera& camera, std::span<const Pose> poses,
                    const Eigen::AlignedBox3f& ground, int x, int y, int width, int height) {
  if (width <= 0 || height <= 0) return;
  triangles_.clear();
  lines_.clear();
  AddGrid(ground);
  for (const Pose& p : poses) {
    Eigen::AlignedBox3f box;
    for (size_t j = 0; j < p.joints.size(); ++j) {
      if ((*p.bones)[j]) box.extend(p.joints[j]);
    }
    const float size = box.isEmpty() ? 1.0f : std::max(box.sizes().maxCoeff(), 1e-3f);
    attached_.assign(p.joints.size(), 0);
    for (size_t j = 0; j < p.joints.size(); ++j) {
      if (!(*p.bones)[j]) continue;
      const int parent = (*p.parents)[j];
      const float length = (p.joints[j] - p.joints[size_t(parent)]).norm();
      AddBone(p.joints[size_t(parent)], p.joints[j], std::min(0.1f * length, 0.025f * size),
              p.color);
      attached_[j] = attached_[size_t(parent)] = 1;
    }
    for (size_t j = 0; j < p.joints.size(); ++j) {
      if (attached_[j]) AddJoint(p.joints[j], 0.012f * size, p.color);
    }
  }
  glViewport(x, y, width, height);
  glEnable(GL_DEPTH_TEST);
  glUseProgram(program_);
  const float reach = camera.distance + (ground.isEmpty() ? 0.0f : ground.sizes().norm());
  const Eigen::Matrix4f vp =
      camera.ViewProjection(float(width) / float(height), reach * 1e-3f, reach * 4.0f);
  glUniformMatrix4fv(view_projection_, 1, GL_FALSE, vp.data());  // Eigen is column-major, as GL
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  Submit(lines_, GL_LINES, false);
  Submit(triangles_, GL_TRIANGLES, true);
  glBindVertexArray(0);
  glDisable(GL_DEPTH_TEST);
}

Status WriteFramebufferPng(const std::string& path, int width, int height) {
  if (width <= 0 || height <= 0) return Status::Error("screenshot: empty framebuffer");
  std::vector<uint8_t> pixels(size_t(width) * height * 3), flipped(pixels.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, pixels.data());
  const size_t row = size_t(width) * 3;
  for (int r = 0; r < height; ++r) {  // GL's rows go bottom-up, PNG's top-down
    std::copy_n(&pixels[size_t(height - 1 - r) * row], row, &flipped[size_t(r) * row]);
  }
  // Encoded in memory, then written as every file of the project is (atomically).
  std::string png;
  const auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(append, &png, width, height, 3, flipped.data(), int(row))) {
    return Status::Error("screenshot: PNG encoding failed");
  }
  if (Status s = importers::WriteFileAtomic(path, png); !s.ok()) {
    return Status::Error("screenshot: " + s.message());
  }
  return Status::Ok();
}

}  // namespace mocapdb::sample
