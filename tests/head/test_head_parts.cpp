// ctest: one-process
// Issue 14 on the bundled sample: the head parts (mouth cavity, teeth on a learned jaw, eyeballs, hole
// patches) added by the build, checked where a viewer sees them: the model rendered by the engine with the
// mouth fully open shows no background inside the face and shows its teeth; the eyes are filled; the lower
// teeth follow the chin across the visemes; the scan's holes are closed; golden images of the front and the
// mouth close-up. One sample and one build shared by every case (one process). That the lips never pass
// through the teeth: test_teeth_clearance.cpp (Release pass only: it is long under the sanitizers).
#include <doctest/doctest.h>

#include "head/head_parts_fixture.h"

namespace fs = std::filesystem;
using namespace dh;
using namespace dh::test;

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
