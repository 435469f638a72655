// The coupled inertia the inner loops see (control/inner_loop_tuning.hpp) against the plant's
// composite-rigid-body algorithm (sim/multibody.hpp, itself cross-checked against MuJoCo), and
// the estimator's stability condition over the domain randomisation range.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/sim/plant.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;

TEST_CASE("coupled_rotational_inertia is the plant's mass matrix with translation eliminated",
          "[integration][inertia]") {
  auto& rng = aeromanip_test::rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    sim::PlantParams<double, 3> pp;
    pp.platform = default_platform<double>();
    pp.platform.arm = pp.platform.arm.scaled(1.0 + 0.2 * u(rng));
    pp.randomization.enabled = false;
    sim::Plant<double, 3> plant(pp);
    sim::PlantState<double, 3> s;  // level base (the function's assumption)
    s.q << 1.5 * u(rng), 2.0 * u(rng), 2.0 * u(rng);
    const double payload = trial % 2 == 0 ? 0.0 : 0.25 * (1 + u(rng));
    REQUIRE(plant.reset_nominal(s, payload));
    const auto M = plant.compute_mass_matrix();
    const Eigen::Matrix<double, 6, 6> Mrr = M.bottomRightCorner<6, 6>();
    const Eigen::Matrix<double, 3, 6> Mtr = M.topRightCorner<3, 6>();
    const Eigen::Matrix<double, 6, 6> expected =
        Mrr - Mtr.transpose() * M.topLeftCorner<3, 3>().inverse() * Mtr;
    const auto got =
        coupled_rotational_inertia(pp.platform, Eigen::Vector3d(s.q), payload, pp.payload_radius_m);
    // Two independent sums of the same terms: round-off of a few ulps of the largest entry.
    REQUIRE((got - expected).cwiseAbs().maxCoeff() < 1e-13 * expected.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("The estimator's unfiltered stability condition over the randomisation range",
          "[integration][inertia]") {
  // The default Mbar (the paper's nominal diagonal: composite inertias at q = 0) violates the
  // unfiltered condition lambda_max(M^-1 Mbar) < 2 for many configurations of the free-flying
  // arm (the base yields to a joint torque); design_incremental_inertia() meets it by
  // construction. docs/inner_loop.md reports both ranges and the flights with each.
  const auto p = default_platform<double>();
  IncrementalDesignRange<double> range;
  const auto design = design_incremental_inertia(p, range);
  REQUIRE(design.lambda_max <= range.lambda_max_target * (1 + 1e-9));
  REQUIRE(design.lambda_min > 0);
  // Spot check of the design on configurations off the design grid.
  auto& rng = aeromanip_test::rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  double worst_nominal = 0;
  const Eigen::Matrix<double, 6, 1> nominal = nominal_inertia_diagonal(p);
  for (int k = 0; k < 300; ++k) {
    auto pl = p;
    pl.arm = p.arm.scaled(0.8 + 0.4 * u(rng));
    Eigen::Vector3d q;
    for (int i = 0; i < 3; ++i) {
      const auto& j = p.arm.joints[static_cast<std::size_t>(i)];
      q(i) = j.lower_rad + (j.upper_rad - j.lower_rad) * u(rng);
    }
    const auto M = coupled_rotational_inertia(pl, q, 0.5 * u(rng));
    const auto st = check_mbar_stability_coupled<double, 6>(design.Mbar, M);
    // Off-grid points may exceed the grid's maximum slightly; they must stay stable.
    REQUIRE(st.stable);
    worst_nominal =
        std::max(worst_nominal, check_mbar_stability_coupled<double, 6>(nominal, M).lambda_max);
  }
  REQUIRE(worst_nominal > 2.0);  // the nominal diagonal is outside the unfiltered condition
  if (std::getenv("AEROMANIP_VERBOSE"))
    std::printf("design lambda [%.4f, %.4f]; nominal diagonal lambda_max %.2f (sampled)\n",
                design.lambda_min, design.lambda_max, worst_nominal);
}
