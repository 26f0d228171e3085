// PCA with missing data (offline/sparse/pca_missing.h): round trips on data with a known rank-q subspace,
// noise and the paper's occlusion pattern; the EM's guarantees; the canonical form; degenerate inputs.
#include <doctest/doctest.h>

#include <cstdio>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "sparse/pca_missing.h"
#include "sparse/synthetic_capture.h"

using namespace dh;
using dh::test::make_synthetic_capture;
using dh::test::max_principal_angle_deg;
using dh::test::SyntheticCaptureOptions;

namespace {

// Baseline the issue compares against: fill each missing entry with its coordinate's observed mean, then
// classical PCA. Returns the leading q eigenvectors (3N × q).
Eigen::MatrixXd mean_imputed_pca(const RowMatrixXf& Y, const RowMatrixXu8& observed, int q) {
  const int T = static_cast<int>(Y.rows()), D = static_cast<int>(Y.cols());
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(D), count = Eigen::VectorXd::Zero(D);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < D; ++j)
      if (observed(t, j / 3)) {
        mean(j) += Y(t, j);
        count(j) += 1;
      }
  mean.array() /= count.array().max(1.0);
  Eigen::MatrixXd X(T, D);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < D; ++j) X(t, j) = observed(t, j / 3) ? Y(t, j) - mean(j) : 0.0;
  const Eigen::MatrixXd C = X.transpose() * X / T;
  return symmetric_eigen(C).vectors.rightCols(q).rowwise().reverse();
}

// Data in the head frame (no head motion): the PCA sees exactly the synthetic model + noise.
dh::test::SyntheticCapture still_head(int frames, std::uint64_t seed, double noise = 0.2) {
  SyntheticCaptureOptions o;
  o.frames = frames;
  o.seed = seed;
  o.noise_mm = noise;
  o.head_motion = false;
  return make_synthetic_capture(o);
}

PcaMissingOptions quiet_options(int q = 7) {
  PcaMissingOptions o;
  o.modes = q;
  return o;
}

}  // namespace

TEST_CASE("PCA with missing data recovers a known subspace under the paper's occlusion pattern") {
  const auto s = still_head(2000, 11);
  // The generator really produces the paper's statistics (77 / 17 / 6 %).
  int always = 0, partly = 0, rarely = 0;
  for (int i = 0; i < s.markers.marker_count(); ++i) {
    const double rate = s.markers.observed.col(i).cast<double>().mean();
    always += rate == 1.0;
    partly += rate >= 0.70 && rate <= 0.95;
    rarely += rate < 0.5;
  }
  CHECK(always == doctest::Approx(0.77 * 209).epsilon(0.03));
  CHECK(partly == doctest::Approx(0.17 * 209).epsilon(0.08));
  CHECK(rarely == doctest::Approx(0.06 * 209).epsilon(0.1));

  const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, quiet_options());
  const double em_angle = max_principal_angle_deg(r.modes, s.basis);
  const double imputed_angle =
      max_principal_angle_deg(mean_imputed_pca(s.markers.positions, s.markers.observed, 7), s.basis);
  // Reference: classical PCA of the same truth with the same noise level but nothing missing.
  RowMatrixXf complete = s.truth;
  dh::test::Rng rng(99);
  for (Eigen::Index t = 0; t < complete.rows(); ++t)
    for (Eigen::Index j = 0; j < complete.cols(); ++j) complete(t, j) += static_cast<float>(0.2 * rng.normal());
  const RowMatrixXu8 all_seen = RowMatrixXu8::Ones(complete.rows(), s.markers.marker_count());
  const double complete_angle = max_principal_angle_deg(mean_imputed_pca(complete, all_seen, 7), s.basis);
  std::printf("[pca] max principal angle to the true subspace: EM %.3f deg, mean-imputed PCA %.3f deg, "
              "PCA of complete noisy data %.3f deg (%d iterations, %s, %d patterns)\n",
              em_angle, imputed_angle, complete_angle, r.iterations, to_string(r.stop_reason), r.patterns);
  CHECK(r.initialisation == PcaInitialisation::ReducedPca);
  CHECK(r.stop_reason == PcaStopReason::Tolerance);
  CHECK(em_angle < 1.5);
  CHECK(em_angle < 1.5 * complete_angle);  // 23 % of the markers partly missing cost little
  CHECK(imputed_angle > 4 * em_angle);  // missing-not-at-random breaks the naive method

  // σ_k: the true coefficient spread (canonical σ of the noise-free truth) within a few percent.
  Eigen::MatrixXd centred = s.alpha.rowwise() - s.alpha.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred / s.alpha.rows();
  const Eigen::VectorXd truth_sigma = symmetric_eigen(cov, false).values.reverse().cwiseSqrt();
  for (int k = 0; k < 7; ++k) CHECK(r.sigma(k) == doctest::Approx(truth_sigma(k)).epsilon(0.03));
  // The observed-entry RMS ends at the noise level: sqrt(3) · 0.2 mm per 3D position.
  CHECK(r.log.back().rms_mm == doctest::Approx(std::sqrt(3.0) * 0.2).epsilon(0.05));
  // The reconstruction of the noise-free truth (all entries, observed or not) is close.
  double error2 = 0;
  for (int t = 0; t < s.truth.rows(); ++t) {
    const Eigen::VectorXd x = r.mean + r.modes * r.coefficients.row(t).transpose();
    error2 += (x - s.truth.row(t).transpose().cast<double>()).squaredNorm();
  }
  const double rms = std::sqrt(error2 / (s.truth.rows() * 209.0));
  std::printf("[pca] RMS error of the reconstructed truth, every marker and frame: %.4f mm\n", rms);
  CHECK(rms < 0.15);
}

TEST_CASE("EM objective never increases and is logged every iteration") {
  const auto s = still_head(1200, 5, 0.5);
  PcaMissingOptions o = quiet_options();
  o.tolerance = 1e-10;  // run long enough to see the tail
  const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, o);
  REQUIRE(r.log.size() >= 3);
  CHECK(static_cast<int>(r.log.size()) == r.iterations);
  for (size_t k = 0; k < r.log.size(); ++k) {
    CHECK(r.log[k].iteration == static_cast<int>(k) + 1);
    if (k > 0) CHECK(r.log[k].objective <= r.log[k - 1].objective * (1 + 1e-10));
  }
  CHECK(r.log.front().objective > r.log.back().objective);
}

TEST_CASE("EM stops on the iteration cap or the tolerance and says which") {
  const auto s = still_head(800, 6);
  PcaMissingOptions capped = quiet_options();
  capped.tolerance = 0;
  capped.max_iterations = 3;
  const PcaMissingResult a = pca_with_missing(s.markers.positions, s.markers.observed, capped);
  CHECK(a.stop_reason == PcaStopReason::MaxIterations);
  CHECK(a.iterations == 3);
  CHECK(a.log.size() == 3);
  CHECK(a.stop_message.find("cap") != std::string::npos);

  PcaMissingOptions loose = quiet_options();
  loose.tolerance = 1e-3;
  const PcaMissingResult b = pca_with_missing(s.markers.positions, s.markers.observed, loose);
  CHECK(b.stop_reason == PcaStopReason::Tolerance);
  CHECK(b.log.back().relative_decrease < 1e-3);
  CHECK(b.stop_message.find("tolerance") != std::string::npos);

  // Exact low-rank data: the residual reaches zero, which is its own reason.
  const auto exact = still_head(400, 7, 0.0);
  PcaMissingOptions tight = quiet_options();
  tight.tolerance = 0;
  tight.max_iterations = 500;
  const PcaMissingResult c = pca_with_missing(exact.markers.positions, exact.markers.observed, tight);
  CHECK(c.log.back().rms_mm < 1e-3);
  CHECK(max_principal_angle_deg(c.modes, exact.basis) < 0.01);
}

TEST_CASE("PCA with missing data is deterministic whatever the thread count") {
  const auto s = still_head(700, 8);
  PcaMissingOptions one = quiet_options(), two = quiet_options();
  one.threads = 1;
  two.threads = 2;
  const PcaMissingResult a = pca_with_missing(s.markers.positions, s.markers.observed, one);
  const PcaMissingResult b = pca_with_missing(s.markers.positions, s.markers.observed, two);
  const PcaMissingResult c = pca_with_missing(s.markers.positions, s.markers.observed, two);
  CHECK(a.modes == b.modes);
  CHECK(a.mean == b.mean);
  CHECK(a.sigma == b.sigma);
  CHECK(b.modes == c.modes);
  CHECK(a.iterations == b.iterations);
}

TEST_CASE("Canonical modes: orthonormal, sorted by variance, fixed signs, uncorrelated coefficients") {
  const auto s = still_head(900, 9);
  const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, quiet_options());
  const int q = static_cast<int>(r.modes.cols());
  CHECK((r.modes.transpose() * r.modes - Eigen::MatrixXd::Identity(q, q)).cwiseAbs().maxCoeff() < 1e-10);
  for (int k = 1; k < q; ++k) CHECK(r.sigma(k) <= r.sigma(k - 1));
  for (int k = 0; k < q; ++k) {
    Eigen::Index at = 0;
    r.modes.col(k).cwiseAbs().maxCoeff(&at);
    CHECK(r.modes(at, k) > 0);
  }
  const Eigen::MatrixXd centred = r.coefficients.rowwise() - r.coefficients.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred / r.coefficients.rows();
  CHECK(r.coefficients.colwise().mean().cwiseAbs().maxCoeff() < 1e-8);
  CHECK((cov - Eigen::MatrixXd(r.sigma.array().square().matrix().asDiagonal())).cwiseAbs().maxCoeff() <
        1e-8 * r.sigma(0) * r.sigma(0));
  CHECK(r.explained_variance.sum() < 1.0);
  CHECK(r.explained_variance.sum() > 0.99);  // noise is tiny next to the modes
  CHECK(r.total_variance == doctest::Approx(r.sigma.squaredNorm() + 209 * std::pow(r.log.back().rms_mm, 2)));
  // Same data, frames in another order: the same modes (the basis does not depend on the run).
  RowMatrixXf Y = s.markers.positions.colwise().reverse();
  RowMatrixXu8 M = s.markers.observed.colwise().reverse();
  const PcaMissingResult b = pca_with_missing(Y, M, quiet_options());
  CHECK((b.modes - r.modes).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("--variance chooses the smallest q reaching the target") {
  const auto s = still_head(900, 10);
  PcaMissingOptions o;
  o.variance = 0.95;
  const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, o);
  // Per-mode variance shares of the truth: 40² 30² 24² 18² 14² 10² 8² over their sum → 95 % needs 5 modes.
  const std::vector<double> sigma = {40, 30, 24, 18, 14, 10, 8};
  double total = 0, cumulative = 0;
  for (double v : sigma) total += v * v;
  int expected = 0;
  while (cumulative < 0.95 * total) cumulative += sigma[expected] * sigma[expected], ++expected;
  std::printf("[pca] --variance 0.95 chose q = %d (truth says %d)\n", static_cast<int>(r.modes.cols()), expected);
  CHECK(r.modes.cols() == expected);
  CHECK(r.explained_variance.sum() >= 0.93);
}

TEST_CASE("Too few always-seen markers: mean-imputed initialisation, and it says so") {
  auto s = still_head(800, 12);
  // Every marker but two goes missing somewhere: R has 6 coordinates, fewer than q = 7.
  for (int i = 2; i < s.markers.marker_count(); ++i) s.markers.observed((17 * i) % 800, i) = 0;
  for (int i = 2; i < s.markers.marker_count(); ++i)
    s.markers.positions.block<1, 3>((17 * i) % 800, 3 * i).setZero();
  const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, quiet_options());
  CHECK(r.always_observed.size() == 2);
  CHECK(r.initialisation == PcaInitialisation::MeanImputedPca);
  CHECK(r.initialisation_note.find("only 2 markers") != std::string::npos);
  CHECK(r.initialisation_note.find("mean-imputed") != std::string::npos);
  CHECK(r.modes.allFinite());
  CHECK(max_principal_angle_deg(r.modes, s.basis) < 2.0);
}

TEST_CASE("Degenerate inputs: never-observed marker, q too large, rank too small, empty frames") {
  auto s = still_head(300, 13);
  PcaMissingOptions o = quiet_options();
  o.labels = s.markers.labels;

  SUBCASE("a marker never observed is an error that names it") {
    s.markers.observed.col(4).setZero();
    s.markers.positions.middleCols(12, 3).setZero();
    CHECK_THROWS_WITH_AS(pca_with_missing(s.markers.positions, s.markers.observed, o),
                         doctest::Contains("marker F5 is never observed"), dh::Error);
  }
  SUBCASE("more modes than frames allow") {
    o.modes = 300;
    CHECK_THROWS_WITH_AS(pca_with_missing(s.markers.positions, s.markers.observed, o),
                         doctest::Contains("allow at most 299"), dh::Error);
  }
  SUBCASE("a missing entry that is not stored as 0 is refused") {
    s.markers.observed(10, 3) = 0;
    CHECK_THROWS_WITH_AS(pca_with_missing(s.markers.positions, s.markers.observed, o),
                         doctest::Contains("frame 10, marker #3 is marked missing"), dh::Error);
  }
  SUBCASE("zero modes") {
    o.modes = 0;
    CHECK_THROWS_AS(pca_with_missing(s.markers.positions, s.markers.observed, o), dh::Error);
  }
  SUBCASE("data that vary in fewer directions than q") {
    // Exactly rank 7 and complete (with missing entries the extra modes are free where data are absent).
    SyntheticCaptureOptions fo;
    fo.frames = 300;
    fo.seed = 14;
    fo.noise_mm = 0;
    fo.head_motion = false;
    fo.paper_missing = false;
    const auto flat = make_synthetic_capture(fo);
    o.modes = 9;
    CHECK_THROWS_WITH_AS(pca_with_missing(flat.markers.positions, flat.markers.observed, o),
                         doctest::Contains("the data vary in only 7 independent directions"), dh::Error);
  }
  SUBCASE("frames with nothing observed are ignored, with a warning, and change nothing") {
    const PcaMissingResult before = pca_with_missing(s.markers.positions, s.markers.observed, o);
    RowMatrixXf Y(302, s.markers.positions.cols());
    RowMatrixXu8 M(302, s.markers.observed.cols());
    Y << s.markers.positions.topRows(100), RowMatrixXf::Zero(1, Y.cols()), s.markers.positions.bottomRows(200),
        RowMatrixXf::Zero(1, Y.cols());
    M << s.markers.observed.topRows(100), RowMatrixXu8::Zero(1, M.cols()), s.markers.observed.bottomRows(200),
        RowMatrixXu8::Zero(1, M.cols());
    const PcaMissingResult after = pca_with_missing(Y, M, o);
    CHECK(after.empty_frames == 2);
    REQUIRE(!after.warnings.empty());
    CHECK(after.warnings.front().find("2 frames have no marker observed") != std::string::npos);
    CHECK((after.modes - before.modes).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(after.coefficients.row(100).isZero());
    CHECK(after.always_observed.size() == before.always_observed.size());
  }
  SUBCASE("a marker seen in fewer frames than modes gets finite entries and a warning") {
    for (int t = 0; t < 300; ++t)
      if (t != 3 && t != 150) {
        s.markers.observed(t, 7) = 0;
        s.markers.positions.block<1, 3>(t, 21).setZero();
      }
    const PcaMissingResult r = pca_with_missing(s.markers.positions, s.markers.observed, o);
    CHECK(r.modes.allFinite());
    bool warned = false;
    for (const auto& w : r.warnings) warned |= w.find("F8 is seen in only 2 frames") != std::string::npos;
    CHECK(warned);
  }
}
