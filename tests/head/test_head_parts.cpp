// ctest: one-process
// Issue 14 on the bundled sample: the head parts (mouth cavity, teeth on a learned jaw, eyeballs, hole
// patches) added by the build, checked where a viewer sees them: the model rendered by the engine with the
// mouth fully open shows no background inside the face and shows its teeth; the eyes are filled; the lips
// never pass through the teeth for coefficients within 3σ; the lower teeth follow the chin across the
// visemes; the scan's holes are closed; golden images of the front and the mouth close-up. One sample and
// one build shared by every case (one process).
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "common/front_view.h"
#include "common/mesh_boundary.h"
#include "common/surface_distance.h"
#include "dense/built_sample.h"
#include "engine/engine_test_support.h"
#include "model_geometry.h"
#include "srgb_image.h"

namespace fs = std::filesystem;
using namespace dh;
using namespace dh::test;

namespace {

const BuiltSample& sample() {
  static const BuiltSample s = [] {
    BuildOptions o;
    o.leave_one_out = false;
    o.mouth_openings = false;
    return build_sample(sample_synth_options("apfel", true, 1200), o);
  }();
  return s;
}
const DenseModel& model() { return sample().build.model; }
const HeadPartsResult& parts() { return sample().build.parts; }

fs::path output_dir() {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "head";
  fs::create_directories(dir);
  return dir;
}

const ModelPart& part(const DenseModel& m, const std::string& name) {
  for (const ModelPart& p : m.parts)
    if (p.name == name) return p;
  FAIL("the model has no part " << name);
  throw 0;
}

// Row-major V × 3 shape of a linear shape (mean V × 3, modes 3V × q) at α.
RowMatrixX3f blend(const RowMatrixX3f& mean, const Eigen::MatrixXf& modes, const Eigen::VectorXf& alpha) {
  const Eigen::VectorXf d = modes * alpha;
  return mean + Eigen::Map<const RowMatrixX3f>(d.data(), mean.rows(), 3);
}

Eigen::VectorXf along_mode(const DenseModel& m, int k, double sigmas) {
  Eigen::VectorXf a = Eigen::VectorXf::Zero(m.mode_count());
  a[k] = static_cast<float>(sigmas * m.sigma[k]);
  return a;
}

// Mode 1 at the extreme (±3σ) where the chin goes down: the mouth fully open.
Eigen::VectorXf mouth_open(const DenseModel& m) {
  const JawMotion& jaw = *parts().jaw;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // the model's convention (glTF): y up
  double chin_down = 0;
  for (int v : jaw.chin_vertices) chin_down -= up.dot(m.position_modes.block<3, 1>(3 * v, 0).cast<double>());
  return along_mode(m, 0, chin_down > 0 ? 3.0 : -3.0);
}

// Background pixels (coverage < ½) that no path of background pixels joins to the image's border: holes
// in the face's silhouette.
int enclosed_background(const FrameImages& f) {
  const int W = f.width, H = f.height;
  std::vector<std::uint8_t> reached(size_t(W) * H, 0);
  std::vector<int> stack;
  auto background = [&](int i) { return f.rgba[4 * size_t(i) + 3] < 0.5f; };
  for (int x = 0; x < W; ++x) stack.push_back(x), stack.push_back((H - 1) * W + x);
  for (int y = 0; y < H; ++y) stack.push_back(y * W), stack.push_back(y * W + W - 1);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (reached[i] || !background(i)) continue;
    reached[i] = 1;
    const int x = i % W, y = i / W;
    if (x > 0) stack.push_back(i - 1);
    if (x + 1 < W) stack.push_back(i + 1);
    if (y > 0) stack.push_back(i - W);
    if (y + 1 < H) stack.push_back(i + W);
  }
  int enclosed = 0;
  for (int i = 0; i < W * H; ++i) enclosed += background(i) && !reached[i];
  return enclosed;
}

// Pixels whose colour is the marker `channel` (0 red, 1 green, 2 blue) and nothing else, within a square of
// `half` pixels around `centre` (the whole image when half < 0).
int marked_pixels(const FrameImages& f, int channel, glm::vec2 centre = {0, 0}, int half = -1) {
  int count = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      if (half >= 0 && (std::abs(x - int(centre.x)) > half || std::abs(y - int(centre.y)) > half)) continue;
      const float* p = &f.rgba[4 * (size_t(y) * f.width + x)];
      const float c = p[channel], others = p[0] + p[1] + p[2] - c;
      count += c > 0.02f && c > 4 * others;
    }
  return count;
}

glm::vec2 pixel_of(const HeadlessRenderer& r, const Eigen::Vector3d& p, int width, int height) {
  const glm::vec4 clip = r.camera().proj * r.camera().view * glm::vec4(float(p.x()), float(p.y()), float(p.z()), 1.0f);
  return {(clip.x / clip.w * 0.5f + 0.5f) * width, (clip.y / clip.w * 0.5f + 0.5f) * height};
}

// Ray parity along a direction no mesh edge of ours lines up with: inside a closed mesh or not.
bool inside_closed_mesh(const RowMatrixX3f& x, const RowMatrixX3i& triangles, const Eigen::Vector3f& p) {
  const Eigen::Vector3f d = Eigen::Vector3f(1.0f, 0.0137f, 0.0071f).normalized();
  int crossings = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3f a = x.row(triangles(f, 0)), b = x.row(triangles(f, 1)), c = x.row(triangles(f, 2));
    const Eigen::Vector3f e1 = b - a, e2 = c - a, h = d.cross(e2);
    const float det = e1.dot(h);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f s = p - a;
    const float u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3f qv = s.cross(e1);
    const float v = d.dot(qv) / det;
    if (v < 0 || u + v > 1) continue;
    crossings += e2.dot(qv) / det > 0;
  }
  return crossings % 2 == 1;
}

}  // namespace

TEST_CASE("the build adds a mouth cavity, both rows of teeth, two eyeballs and closes the scan's holes") {
  const DenseModel& m = model();
  const HeadPartsResult& r = parts();
  for (const std::string& line : r.messages) MESSAGE(line);
  REQUIRE(r.openings.mouth >= 0);
  CHECK(r.openings.eyes.size() == 2);
  CHECK(r.holes_closed == static_cast<int>(r.openings.holes.size()));
  CHECK(r.holes_closed >= 2);  // the synthetic scanner leaves 3-5 holes of 2.5-5 mm radius
  for (const char* name : {"mouth_cavity", "upper_teeth", "lower_teeth", "eyes", "hole_patches"}) {
    const ModelPart& p = part(m, name);
    CHECK(p.position_modes.cols() == m.mode_count());
    CHECK(p.position_modes.allFinite());
  }
  // The face with its patches (as the engine draws it) has no boundary left but its border, the mouth and
  // the two eyes; without the patches it had every hole.
  const ModelGeometry g = model_geometry(m);
  RowMatrixX3i triangles = Eigen::Map<const RowMatrixX3i>(g.triangles.data(), Eigen::Index(g.triangles.size() / 3), 3);
  std::vector<Eigen::Index> face_and_patches;
  Eigen::Index first = 0;
  for (const ModelPart& p : m.parts) {
    if (p.name == "hole_patches")
      for (Eigen::Index f = 0; f < p.mesh.triangle_count(); ++f) face_and_patches.push_back(g.face_triangle_count + first + f);
    first += p.mesh.triangle_count();
  }
  RowMatrixX3i closed(g.face_triangle_count + Eigen::Index(face_and_patches.size()), 3);
  closed.topRows(g.face_triangle_count) = triangles.topRows(g.face_triangle_count);
  for (size_t i = 0; i < face_and_patches.size(); ++i) closed.row(g.face_triangle_count + Eigen::Index(i)) = triangles.row(face_and_patches[i]);
  const size_t before = boundary_loops(m.mean.triangles, m.vertex_count()).size();
  const size_t after = boundary_loops(closed, g.vertex_count).size();
  MESSAGE("boundary loops: " << before << " on the face, " << after << " with the patches");
  CHECK(before == 4 + r.openings.holes.size() + r.openings.left_open.size());
  CHECK(after == 4 + r.openings.left_open.size());
}

TEST_CASE("the mouth fully open shows no background inside the face, and shows the teeth") {
  ValidationGuard guard;
  {
    const int W = 320, H = 320;
    HeadlessOptions o = test_render_options(W, H);
    o.data_channels = false;
    const Eigen::VectorXf open = mouth_open(model());
    // The model as built, then with the parts marked: teeth pure green, eyes pure blue.
    DenseModel marked = model();
    for (ModelPart& p : marked.parts) {
      if (p.name == "upper_teeth" || p.name == "lower_teeth") p.albedo.rowwise() = Eigen::RowVector3f(0, 1, 0);
      if (p.name == "eyes") p.albedo.rowwise() = Eigen::RowVector3f(0, 0, 1);
    }
    DenseModel bare = model();
    bare.parts.clear();
    for (CameraView view : {CameraView::front, CameraView::mouth}) {
      const std::string view_name = camera_view_name(view);
      CAPTURE(view_name);
      o.camera.view = view;
      HeadlessRenderer as_built(model(), o), with_marks(marked, o), without(bare, o);
      const FrameImages frame = as_built.render({open.data(), size_t(open.size())});
      const FrameImages marks = with_marks.render({open.data(), size_t(open.size())});
      const FrameImages holes = without.render({open.data(), size_t(open.size())});
      write_png(output_dir() / (std::string("open_") + camera_view_name(view) + ".png"), srgb8_image(frame, false));
      write_png(output_dir() / (std::string("open_bare_") + camera_view_name(view) + ".png"), srgb8_image(holes, false));
      const int enclosed = enclosed_background(frame), enclosed_bare = enclosed_background(holes);
      const int teeth = marked_pixels(marks, 1);
      MESSAGE(camera_view_name(view) << ": enclosed background pixels " << enclosed << " (without the parts "
                                     << enclosed_bare << "), teeth pixels " << teeth);
      CHECK(enclosed_bare > 100);  // the measure sees the open mouth (and the eyes) of the bare face
      CHECK(enclosed == 0);
      CHECK(teeth > (view == CameraView::mouth ? 300 : 60));
      if (view == CameraView::front) {
        // Both eyeballs seen in their openings.
        for (const Eigen::Vector3d& c : parts().eye_centres) {
          const int eye = marked_pixels(marks, 2, pixel_of(with_marks, c, W, H), 12);
          MESSAGE("eye at (" << c.transpose() << "): " << eye << " eyeball pixels");
          CHECK(eye > 20);
        }
      }
    }
  }
  guard.check();
}

TEST_CASE("the lips never pass through the teeth for coefficients within 3 sigma") {
  const DenseModel& m = model();
  const int q = m.mode_count();
  const std::vector<int>& rim = parts().openings.loops[parts().openings.mouth].vertices;
  const std::vector<double> band = surface_distance(m.mean.positions, m.mean.triangles, rim, 15.0);
  std::vector<int> lips;
  for (size_t v = 0; v < band.size(); ++v)
    if (std::isfinite(band[v])) lips.push_back(int(v));
  // α: ±3σ along every mode, every viseme, and 300 draws inside the 3σ ellipsoid (uniform in the ball).
  std::vector<Eigen::VectorXf> alphas;
  for (int k = 0; k < q; ++k) alphas.push_back(along_mode(m, k, 3)), alphas.push_back(along_mode(m, k, -3));
  for (const auto& [label, alpha] : m.visemes) alphas.push_back(alpha.cast<float>());
  std::mt19937 rng(14);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u;
  for (int i = 0; i < 300; ++i) {
    Eigen::VectorXd d = Eigen::VectorXd::NullaryExpr(q, [&] { return g(rng); });
    d *= 3.0 * std::pow(u(rng), 1.0 / q) / d.norm();
    alphas.push_back(d.cwiseProduct(m.sigma).cast<float>());
  }
  // Two measures per row of teeth, each with the teeth as built and moved 12 mm forward (the tests can
  // fail): lip vertices inside a tooth's solid, and tooth vertices in front of the skin seen from the front
  // (a lip that passed behind a tooth: where the face covers the pixel, the tooth is nearer the viewer).
  const FrontViewFrame front;  // the model's convention: looking along −z, y up
  struct Count {
    int inside = 0, in_front = 0;
  };
  auto count = [&](const ModelPart& teeth, const Eigen::Vector3f& shift) {
    Count c;
    for (const Eigen::VectorXf& a : alphas) {
      RowMatrixX3f t = blend(teeth.mesh.positions, teeth.position_modes, a);
      t.rowwise() += shift.transpose();
      const Eigen::Vector3f lo = t.colwise().minCoeff(), hi = t.colwise().maxCoeff();
      const RowMatrixX3f face = blend(m.mean.positions, m.position_modes, a);
      for (int v : lips) {
        const Eigen::Vector3f p = face.row(v);
        if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
        c.inside += inside_closed_mesh(t, teeth.mesh.triangles, p);
      }
      const Eigen::MatrixX3d td = t.cast<double>();
      ViewBox box = view_bounds(td, front, 2.0);
      const FrontView view = render_front_view(face.cast<double>(), m.mean.triangles, front, box, 0.5);
      for (Eigen::Index v = 0; v < td.rows(); ++v) {
        const Eigen::Vector2d xy = front.project(td.row(v).transpose());
        const int x = int((xy.x() - view.box.x_min) / view.pixel_mm), y = int((view.box.y_max - xy.y()) / view.pixel_mm);
        if (x < 0 || y < 0 || x >= view.width || y >= view.height || !view.covered(x, y)) continue;
        c.in_front += td(v, 2) > view.depth[size_t(y) * view.width + x] + 0.2;
      }
    }
    return c;
  };
  for (const std::string name : {"upper_teeth", "lower_teeth"}) {
    CAPTURE(name);
    const Count built = count(part(m, name), Eigen::Vector3f::Zero());
    const Count forward = count(part(m, name), Eigen::Vector3f(0, 0, 12));
    MESSAGE(name << " over " << alphas.size() << " coefficient vectors: lip vertices inside a tooth " << built.inside
                 << ", tooth vertices in front of the skin " << built.in_front << " (teeth 12 mm forward: "
                 << forward.inside << " and " << forward.in_front << ")");
    CHECK(built.inside == 0);
    CHECK(built.in_front == 0);
    CHECK(forward.inside + forward.in_front > 0);
  }
}

TEST_CASE("the lower teeth follow the chin across the visemes, the upper teeth stay with the head") {
  const DenseModel& m = model();
  const JawMotion& jaw = *parts().jaw;
  const ModelPart& lower = part(m, "lower_teeth");
  const ModelPart& upper = part(m, "upper_teeth");
  std::vector<double> chin, incisors;
  double upper_motion = 0;
  for (const auto& [label, alpha] : m.visemes) {
    const Eigen::VectorXf a = alpha.cast<float>();
    const RowMatrixX3f face = blend(m.mean.positions, m.position_modes, a);
    double c = 0;
    for (int v : jaw.chin_vertices) c += face(v, 1) - m.mean.positions(v, 1);
    chin.push_back(c / double(jaw.chin_vertices.size()));
    const RowMatrixX3f t = blend(lower.mesh.positions, lower.position_modes, a);
    incisors.push_back((t.col(1) - lower.mesh.positions.col(1)).cast<double>().maxCoeff() +
                       (t.col(1) - lower.mesh.positions.col(1)).cast<double>().minCoeff());
    incisors.back() *= 0.5;
    upper_motion = std::max<double>(upper_motion, (blend(upper.mesh.positions, upper.position_modes, a) - upper.mesh.positions).cwiseAbs().maxCoeff());
  }
  const Eigen::Map<const Eigen::VectorXd> x(chin.data(), Eigen::Index(chin.size())), y(incisors.data(), Eigen::Index(incisors.size()));
  const Eigen::VectorXd xc = x.array() - x.mean(), yc = y.array() - y.mean();
  const double r = xc.dot(yc) / (xc.norm() * yc.norm()), slope = xc.dot(yc) / xc.squaredNorm();
  MESSAGE("vertical motion across " << chin.size() << " visemes: chin " << x.minCoeff() << " … " << x.maxCoeff()
                                    << " mm, lower teeth " << y.minCoeff() << " … " << y.maxCoeff()
                                    << " mm; correlation " << r << ", slope " << slope);
  CHECK(x.maxCoeff() - x.minCoeff() > 3.0);  // the visemes do move the jaw
  CHECK(r > 0.95);
  CHECK(slope > 0.6);
  CHECK(slope < 1.4);
  CHECK(upper_motion == 0.0);
}

TEST_CASE("the eyeballs sit behind the lids: every eye-rim vertex on or outside its sphere") {
  // (The part also holds each eye's socket, a larger sphere's back kept behind the face.)
  const DenseModel& m = model();
  const HeadPartsResult& r = parts();
  REQUIRE(r.eye_centres.size() == 2);
  const ModelPart& eyes = part(m, "eyes");
  for (size_t e = 0; e < 2; ++e) {
    const Eigen::Vector3d c = r.eye_centres[e];
    const double radius = r.eye_radii[e];
    int on_sphere = 0;  // the eyeball's vertices (the socket's lie further out)
    for (Eigen::Index v = 0; v < eyes.vertex_count(); ++v)
      on_sphere += std::abs((eyes.mesh.positions.row(v).transpose().cast<double>() - c).norm() - radius) < 1e-3;
    CHECK(on_sphere > 300);
    double nearest = 1e9;
    for (int v : r.openings.loops[r.openings.eyes[e]].vertices)
      nearest = std::min(nearest, (m.mean.positions.row(v).transpose().cast<double>() - c).norm());
    MESSAGE("eye " << e << ": radius " << radius << " mm, nearest rim vertex " << nearest << " mm from the centre");
    CHECK(nearest >= radius);
    CHECK(nearest < radius + 3.0);  // … and close to it: the lids rest on the eyeball
  }
}

TEST_CASE("golden images of the sample with its parts: front and mouth close-up") {
  ValidationGuard guard;
  {
    HeadlessOptions o = test_render_options(256, 256);
    o.data_channels = false;
    Eigen::VectorXf a = mouth_open(model()) * (2.0f / 3.0f);  // 2σ open: lips, teeth and cavity in view
    for (CameraView view : {CameraView::front, CameraView::mouth}) {
      o.camera.view = view;
      HeadlessRenderer renderer(model(), o);
      const Image actual = srgb8_image(renderer.render({a.data(), size_t(a.size())}), false);
      const std::string name = std::string("sample_") + camera_view_name(view) + "_256";
      check_golden(actual, fs::path(DENSEHEAD_SOURCE_DIR) / "tests/head/golden" / (name + ".png"), output_dir(), name);
    }
  }
  guard.check();
}
