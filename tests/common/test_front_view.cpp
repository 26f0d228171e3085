// The front view's openings (common/front_view.h): the enclosed background nearest a point, and the
// background counted at an opening with what of it spills out of the opening's box. A 40 × 40 mm plate with
// a 20 × 5 mm opening and, 1 mm above it, a 16 × 1 mm slit (closed lips that do not quite meet lie there).
#include <doctest/doctest.h>

#include <vector>

#include "common/front_view.h"

using namespace dh;

namespace {

// The plate: 1 mm squares over [-20, 20]², in the plane z = 0 facing +z, less the squares `hole` says.
template <typename Hole>
void plate(Hole&& hole, Eigen::MatrixX3d* positions, RowMatrixX3i* triangles) {
  const int n = 40;
  positions->resize((n + 1) * (n + 1), 3);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) positions->row(y * (n + 1) + x) << x - 20.0, y - 20.0, 0.0;
  std::vector<Eigen::Vector3i> faces;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (hole(x - 20, y - 20)) continue;
      const int a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
      faces.emplace_back(a, b, d), faces.emplace_back(a, d, c);
    }
  triangles->resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) triangles->row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
}

bool in_opening(int x, int y) { return x >= -10 && x < 10 && y >= -5 && y < 0; }  // 100 mm²
bool in_slit(int x, int y) { return x >= -8 && x < 8 && y == 1; }                  // 16 mm², 1 mm above

}  // namespace

TEST_CASE("front view: the opening's box, and the background at it with what spills out of the box") {
  Eigen::MatrixX3d open_positions, slit_positions;
  RowMatrixX3i open_triangles, slit_triangles;
  plate([](int x, int y) { return in_opening(x, y); }, &open_positions, &open_triangles);
  plate([](int x, int y) { return in_opening(x, y) || in_slit(x, y); }, &slit_positions, &slit_triangles);
  const FrontViewFrame frame;
  const ViewBox whole{-25, 25, -25, 25};

  // The opening is enclosed; the background around the plate is not.
  const FrontView open_view = render_front_view(open_positions, open_triangles, frame, whole, 0.25);
  const ViewBox box = enclosed_background_box(open_view, {0, -2});
  CHECK(box.x_min == doctest::Approx(-10).epsilon(0.01));
  CHECK(box.x_max == doctest::Approx(10).epsilon(0.01));
  CHECK(box.y_min == doctest::Approx(-5).epsilon(0.01));
  CHECK(box.y_max == doctest::Approx(0).epsilon(0.01));

  // Measured in the box grown by 4 mm: the opening alone, then the opening and the slit above the box.
  const ViewBox window{box.x_min - 4, box.x_max + 4, box.y_min - 4, box.y_max + 4};
  const double open_area = background_area_near(render_front_view(open_positions, open_triangles, frame, window, 0.25), box);
  const double slit_area = background_area_near(render_front_view(slit_positions, slit_triangles, frame, window, 0.25), box);
  CHECK(open_area == doctest::Approx(100).epsilon(0.03));
  CHECK(slit_area == doctest::Approx(116).epsilon(0.03));

  // A window as large as the box: the opening reaches the window's border and still counts, being in the box.
  const double tight = background_area_near(render_front_view(open_positions, open_triangles, frame, box, 0.25), box);
  CHECK(tight == doctest::Approx(100).epsilon(0.03));

  // The background around the plate (it reaches the border, outside the box) never counts.
  const ViewBox corner{-25, -5, -25, -5};
  CHECK(background_area_near(render_front_view(open_positions, open_triangles, frame, corner, 0.25), ViewBox{-12, -6, -12, -6}) == 0);
}
