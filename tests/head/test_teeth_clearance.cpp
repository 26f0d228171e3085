// ctest: one-process, release-only
// Issue 14: the lips never pass through the teeth. 329 coefficient vectors (±3σ on every mode, the 15
// visemes, 300 random draws inside the 3σ ellipsoid), for each a point-in-solid test of every lip vertex
// against the teeth and a CPU front view of the face against every tooth vertex: 10 s in the Release
// build, over 7 minutes under the sanitizers, so it runs in the Release pass only (the sanitizer pass builds
// and renders the same parts through test_head_parts.cpp).
#include <doctest/doctest.h>

#include "head/head_parts_fixture.h"

using namespace dh;
using namespace dh::test;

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

