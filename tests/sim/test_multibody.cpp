// CRBA vs RNEA (the two algorithms of sim/multibody.hpp against each other), closed forms for
// the base block and gravity, and kinetic energy against finite differences of
// kinematics/forward_kinematics (an independent implementation of the link poses).
#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/sim/multibody.hpp"
#include "aeromanip/sim/plant.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;
using namespace aeromanip::sim;
using aeromanip_test::AllocationGuard;

namespace {
template <typename S>
MultibodyModel<S, 3> random_model(std::uint64_t seed) {
  PlantParams<S, 3> pp;
  Plant<S, 3> plant(pp);
  plant.reset(seed);  // randomised link lengths, payload
  return plant.model();
}
template <typename S>
PlantState<S, 3> random_state() {
  PlantState<S, 3> s;
  s.p_WB = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
  s.q_WB = aeromanip_test::random_quaternion<S>();
  s.q = aeromanip_test::uniform_vector<S, 3>(S(-1.5), S(1.5));
  s.v_WB = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
  s.omega_B = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
  s.q_dot = aeromanip_test::uniform_vector<S, 3>(S(-4), S(4));
  return s;
}
}  // namespace

TEMPLATE_TEST_CASE("CRBA mass matrix equals RNEA columns", "[sim][multibody]", float, double) {
  using S = TestType;
  using V9 = Eigen::Matrix<S, 9, 1>;
  aeromanip_test::rng(11);
  MultibodyData<S, 3> data;
  for (int trial = 0; trial < 50; ++trial) {
    const auto model = random_model<S>(static_cast<std::uint64_t>(trial + 1));
    const auto x = random_state<S>();
    REQUIRE(compute_kinematics(model, data, x.q_WB, x.q));
    crba(data);
    const V9 v = Plant<S, 3>::velocity_vector(x);
    const V9 h = rnea(model, data, v, V9::Zero());
    const S scale = data.M.cwiseAbs().maxCoeff();
    for (int k = 0; k < 9; ++k) {
      // Column k of M: RNEA with unit acceleration, zero velocity, no gravity.
      const V9 col = rnea(model, data, V9::Zero(), V9::Unit(k), false);
      INFO("trial " << trial << " column " << k << "\nCRBA " << data.M.col(k).transpose()
                    << "\nRNEA " << col.transpose());
      // Both are O(10) flops chains on O(1) numbers: a few hundred eps of the largest entry.
      CHECK((col - data.M.col(k)).cwiseAbs().maxCoeff() <=
            S(50) * aeromanip_test::tol<S>() * scale);
    }
    // Linearity in qacc: rnea(v, a) = M a + h.
    const V9 a = aeromanip_test::uniform_vector<S, 9>(S(-5), S(5));
    const V9 lhs = rnea(model, data, v, a);
    const V9 rhs = data.M * a + h;
    CHECK((lhs - rhs).cwiseAbs().maxCoeff() <=
          S(50) * aeromanip_test::tol<S>() * (S(1) + rhs.cwiseAbs().maxCoeff()));
    // Symmetric positive definite.
    CHECK((data.M - data.M.transpose()).cwiseAbs().maxCoeff() <= aeromanip_test::tol<S>() * scale);
    Eigen::LLT<Eigen::Matrix<S, 9, 9>> llt(data.M);
    CHECK(llt.info() == Eigen::Success);
  }
}

TEMPLATE_TEST_CASE("Base block and gravity bias match closed forms", "[sim][multibody]", float,
                   double) {
  using S = TestType;
  using V9 = Eigen::Matrix<S, 9, 1>;
  aeromanip_test::rng(12);
  MultibodyData<S, 3> data;
  const auto model = random_model<S>(7);
  for (int trial = 0; trial < 20; ++trial) {
    const auto x = random_state<S>();
    compute_kinematics(model, data, x.q_WB, x.q);
    crba(data);
    const S m = total_mass(data);
    const Vector3<S> c = com_B(data);
    const Matrix3<S> R = x.q_WB.toRotationMatrix();
    const S e = S(20) * aeromanip_test::tol<S>();
    CHECK((data.M.template block<3, 3>(0, 0) - m * Matrix3<S>::Identity()).norm() <= e * m);
    // d(p + R c)/d omega_B = -R [c]x, times mass.
    CHECK((data.M.template block<3, 3>(0, 3) + m * R * hat(c)).norm() <= e * m);
    // Gravity at rest: force m g up (in W), moment -c x (m R^T g_W) in B.
    const V9 g = rnea(model, data, V9::Zero(), V9::Zero());
    const Vector3<S> gW = model.gravity_W;
    CHECK((g.template head<3>() + m * gW).norm() <= e * m * S(10));
    CHECK((g.template segment<3>(3) + c.cross(m * (R.transpose() * gW))).norm() <= e * m * S(10));
    // The total was built from the randomised parts: mass = base + links + payload.
    CHECK(m == Approx(model.base.mass_kg + model.arm.total_mass_kg() +
                      (model.payload_attached ? model.payload.mass_kg : S(0)))
                   .epsilon(S(10) * std::numeric_limits<S>::epsilon()));
  }
}

TEST_CASE("Kinetic energy equals finite differences of forward kinematics", "[sim][multibody]") {
  using S = double;
  using V9 = Eigen::Matrix<S, 9, 1>;
  aeromanip_test::rng(13);
  MultibodyData<S, 3> data;
  auto model = random_model<S>(3);
  model.payload_attached = false;  // forward_kinematics knows the arm links only
  model.finalize();
  for (int trial = 0; trial < 20; ++trial) {
    const auto x = random_state<S>();
    compute_kinematics(model, data, x.q_WB, x.q);
    crba(data);
    const V9 v = Plant<S, 3>::velocity_vector(x);
    const S eps = 1e-6;
    PlantState<S, 3> xp = x, xm = x;
    Plant<S, 3>::integrate_position(xp, x, v, eps);
    Plant<S, 3>::integrate_position(xm, x, v, -eps);
    const auto fp = forward_kinematics(model.arm, SE3<S>(xp.q_WB, xp.p_WB), xp.q);
    const auto fm = forward_kinematics(model.arm, SE3<S>(xm.q_WB, xm.p_WB), xm.q);
    const auto body_T = [&](const SE3<S>& Tp, const SE3<S>& Tm, const LinkInertia<S>& L) {
      const Vector3<S> vc = (Tp * L.com_m - Tm * L.com_m) / (2 * eps);
      const Vector3<S> w_local =
          so3_log(Matrix3<S>(Tm.rotation().transpose() * Tp.rotation())) / (2 * eps);
      return 0.5 * L.mass_kg * vc.squaredNorm() + 0.5 * w_local.dot(L.inertia_com_kgm2 * w_local);
    };
    S T = body_T(SE3<S>(xp.q_WB, xp.p_WB), SE3<S>(xm.q_WB, xm.p_WB), model.base);
    for (std::size_t i = 0; i < 3; ++i)
      T += body_T(fp.T_W_link[i], fm.T_W_link[i], model.link_inertia[i]);
    // Central differences: O(eps^2) ~ 1e-12 relative, plus roundoff eps_mach/eps ~ 1e-10.
    CHECK(kinetic_energy(data, v) == Approx(T).epsilon(1e-8));
  }
}

TEMPLATE_TEST_CASE("Multibody calls do not allocate", "[sim][multibody][alloc]", float, double) {
  using S = TestType;
  using V9 = Eigen::Matrix<S, 9, 1>;
  const auto model = random_model<S>(5);
  MultibodyData<S, 3> data;
  const auto x = random_state<S>();
  const V9 v = Plant<S, 3>::velocity_vector(x);
  AllocationGuard guard;
  compute_kinematics(model, data, x.q_WB, x.q);
  crba(data);
  bias_forces(model, data, v);
  V9 a;
  const bool ok = cholesky_solve(data.M, data.L, V9(-data.bias), a);
  if (aeromanip_test::allocation_counting_enabled()) REQUIRE(guard.count() == 0);
  REQUIRE(ok);
  CHECK(a.allFinite());
  // Against Eigen's LDLT (an independent factorisation): relative residual at round-off.
  const V9 ref = data.M.ldlt().solve(V9(-data.bias));
  CHECK((a - ref).norm() <= S(100) * aeromanip_test::tol<S>() * ref.norm());
  // Not positive definite: refused.
  Eigen::Matrix<S, 9, 9> bad = data.M;
  bad(8, 8) = -S(1);
  CHECK_FALSE(cholesky_solve(bad, data.L, V9(-data.bias), a));
}

TEST_CASE("Model validation names the problem", "[sim][multibody][bad-input]") {
  auto model = random_model<double>(1);
  CHECK(model.validate() == nullptr);
  auto bad = model;
  bad.base.mass_kg = -1;
  REQUIRE(bad.validate() != nullptr);
  CHECK(std::string(bad.validate()).find("base") != std::string::npos);
  bad = model;
  bad.arm.joints[1].link.inertia_com_kgm2(0, 0) = -1e-4;
  CHECK(bad.validate() != nullptr);
  bad = model;
  bad.arm.joints[2].T_parent_joint = SE3<double>();
  REQUIRE(bad.validate() != nullptr);
  CHECK(std::string(bad.validate()).find("zero link length") != std::string::npos);
  MultibodyData<double, 3> data;
  Eigen::Vector3d q(0, std::nan(""), 0);
  CHECK_FALSE(compute_kinematics(model, data, Eigen::Quaterniond::Identity(), q));
}

TEMPLATE_TEST_CASE("Plant kinematics agree with kinematics/forward_kinematics",
                   "[sim][multibody][kinematics]", float, double) {
  using S = TestType;
  aeromanip_test::rng(14);
  MultibodyData<S, 3> data;
  for (int trial = 0; trial < 20; ++trial) {
    const auto model = random_model<S>(static_cast<std::uint64_t>(trial + 100));
    const auto x = random_state<S>();
    REQUIRE(compute_kinematics(model, data, x.q_WB, x.q));
    const auto f = forward_kinematics(model.arm, SE3<S>(x.q_WB, x.p_WB), x.q);
    REQUIRE(f.valid);
    // Two chains of three 3x3 products and Rodrigues forms on O(1) values: 1e3 epsilon.
    const S e = aeromanip_test::tol<S>();
    for (std::size_t i = 0; i < 3; ++i) {
      CHECK_NEAR_MAT(Matrix3<S>(data.R_WB * data.R_BL[i]), f.T_W_link[i].rotation(), e);
      CHECK_NEAR_MAT(Vector3<S>(x.p_WB + data.R_WB * data.p_BL[i]), f.T_W_link[i].translation(),
                     e * S(4));
      CHECK_NEAR_MAT(Vector3<S>(data.R_WB * data.S_ang[i]), f.axis_W[i], e);
      CHECK_NEAR_MAT(data.S_lin[i], Vector3<S>(data.p_BL[i].cross(data.S_ang[i])), e);
    }
    // The model's total mass is the one the kinematics pass distributes over the bodies.
    CHECK(model.total_mass_kg() ==
          Approx(total_mass(data)).epsilon(S(8) * std::numeric_limits<S>::epsilon()));
  }
}

TEMPLATE_TEST_CASE("Plant Rodrigues rotation equals rotation_about_axis", "[sim][multibody]", float,
                   double) {
  using S = TestType;
  using std::cos;
  using std::sin;
  aeromanip_test::rng(15);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3<S> a = aeromanip_test::random_axis<S>();
    // Large angles and, every fourth trial, tiny ones (so3_exp's series branch).
    const S t = trial % 4 == 0 ? aeromanip_test::uniform<S>(S(-1e-3), S(1e-3))
                               : aeromanip_test::uniform<S>(S(-7), S(7));
    const Matrix3<S> R = sim::detail::axis_rotation(a, sin(t), cos(t));
    // O(1) entries through a dozen flops each: 100 epsilon.
    CHECK_NEAR_MAT(R, rotation_about_axis(a, t), S(100) * std::numeric_limits<S>::epsilon());
  }
}

TEST_CASE("Algorithms write the Data field they name and return it", "[sim][multibody]") {
  using V9 = Eigen::Matrix<double, 9, 1>;
  aeromanip_test::rng(16);
  const auto model = random_model<double>(9);
  MultibodyData<double, 3> data;
  const auto x = random_state<double>();
  REQUIRE(compute_kinematics(model, data, x.q_WB, x.q));
  const V9 v = Plant<double, 3>::velocity_vector(x);
  CHECK(&crba(data) == &data.M);
  const V9 a = aeromanip_test::uniform_vector<double, 9>(-5, 5);
  const auto& tau = rnea(model, data, v, a);
  CHECK(&tau == &data.tau);
  const V9 tau_copy = tau;
  const auto& h = bias_forces(model, data, v);
  CHECK(&h == &data.bias);
  CHECK(data.tau == tau_copy);  // bias_forces leaves the inverse-dynamics result alone
  // rnea with qacc = 0 is the bias, bit for bit (the same code path).
  CHECK(rnea(model, data, v, V9::Zero()) == data.bias);
  // A refused configuration leaves Data as it was.
  const auto before = data.R_BL[2];
  Eigen::Vector3d q_bad = x.q;
  q_bad(1) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(compute_kinematics(model, data, x.q_WB, q_bad));
  CHECK(data.R_BL[2] == before);
}

TEST_CASE("Plant acceleration is NaN for a state the kinematics refuse",
          "[sim][plant][bad-input]") {
  PlantParams<double, 3> pp;
  Plant<double, 3> plant(pp);
  plant.reset(3);
  auto s = plant.state();
  s.q_WB.coeffs() << std::nan(""), 0, 0, 1;  // everything else finite
  const auto qacc = plant.compute_acceleration(s, 0.0);
  CHECK(qacc.array().isNaN().all());
}
