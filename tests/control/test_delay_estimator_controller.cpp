// Tests specific to the paper's controller (control/delay_estimator_controller.hpp): the Euler
// torque map (virtual work), the lumped estimate on a coupled two-link arm against its
// Lagrangian dynamics with a bound derived from L, the Mbar stability helper and the chattering
// it predicts, yaw wrapping, gimbal lock, start-up.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "plants.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

TEMPLATE_TEST_CASE("Euler generalised torque <-> body torque (virtual work)", "[tde]", float,
                   double) {
  using S = TestType;
  aeromanip_test::rng(31);
  for (int k = 0; k < 500; ++k) {
    Vector3<S> rpy = aeromanip_test::uniform_vector<S, 3>(S(-1.2), S(1.2));
    rpy(2) = aeromanip_test::uniform<S>(-kPi<S>, kPi<S>);
    const Vector3<S> tau_B = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
    const Vector3<S> rpy_dot = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    const Vector3<S> tau_eta = euler_torque_from_body_torque(rpy, tau_B);
    // Power is coordinate-free: tau_B . omega_B = tau_eta . rpy_dot with omega_B = E rpy_dot.
    const Vector3<S> omega_B = euler_rates_to_body_rates_matrix(rpy) * rpy_dot;
    REQUIRE(tau_B.dot(omega_B) == Approx(tau_eta.dot(rpy_dot)).margin(S(50) * tol<S>()));
    const auto back = body_torque_from_euler_torque(rpy, tau_eta);
    REQUIRE_FALSE(back.degenerate);
    // |pitch| <= 1.2 -> 1/cos <= 2.8: round-off grows by that factor at most.
    REQUIRE((back.tau_B - tau_B).norm() <= S(20) * tol<S>());
  }
  SECTION("gimbal lock: clamped, finite, flagged") {
    for (const S pitch : {kPi<S> / S(2), -kPi<S> / S(2), S(1.5)}) {
      const auto b = body_torque_from_euler_torque(Vector3<S>(S(0.3), pitch, S(0.1)),
                                                   Vector3<S>(S(1), S(1), S(1)));
      REQUIRE(b.degenerate);
      REQUIRE(b.tau_B.allFinite());
      REQUIRE(b.tau_B.norm() < S(30));  // |E^-T| <= ~1/kEulerTorqueMinCosPitch
    }
  }
}

TEMPLATE_TEST_CASE("Mbar stability helper", "[tde]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 4, 1>;
  const V M(S(0.04), S(0.04), S(0.07), S(0.02));
  REQUIRE(check_mbar_stability<S, 4>(S(0.8) * M, M, M).stable);
  REQUIRE(check_mbar_stability<S, 4>(S(0.8) * M, M, M).worst_norm == Approx(S(0.2)));
  // Nominal Mbar, true inertia anywhere in [0.6, 2] x nominal: worst |1 - 1/0.6| = 2/3.
  const auto r = check_mbar_stability<S, 4>(M, S(0.6) * M, S(2) * M);
  REQUIRE(r.stable);
  REQUIRE(r.worst_norm == Approx(S(2) / S(3)));
  // Mbar >= 2 M_min is unstable; the worst axis is reported.
  V bad = M;
  bad(2) = S(2.5) * M(2);
  const auto u = check_mbar_stability<S, 4>(bad, M, M);
  REQUIRE_FALSE(u.stable);
  REQUIRE(u.worst_axis == 2);
  REQUIRE_FALSE(check_mbar_stability<S, 4>(-M, M, M).stable);
  // Coupled version on a diagonal M agrees with the per-axis one: lambda = Mbar_i / M_i.
  const Eigen::Matrix<S, 4, 4> Md = M.asDiagonal();
  const auto cs = check_mbar_stability_coupled<S, 4>(bad, Md);
  REQUIRE_FALSE(cs.stable);
  REQUIRE(cs.lambda_max == Approx(S(2.5)).epsilon(S(1e-4)));
  REQUIRE(cs.lambda_min == Approx(S(1)).epsilon(S(1e-4)));
}

TEMPLATE_TEST_CASE("Mbar above twice the inertia chatters (and the helper predicts it)", "[tde]",
                   float, double) {
  using S = TestType;
  // Rigid body without actuator lag, filter off, actuator model off: the estimate's own
  // dynamics are a[k+1] - a_d = (1 - Mbar/J)(a[k] - a_d), so Mbar > 2J alternates and grows
  // until the torque limits: chattering at the Nyquist rate.
  const auto plat = default_platform<double>();
  const Eigen::Vector3d J = nominal_inertia_diagonal(plat).head<3>();
  const auto run = [&](double scale, double* chatter, int* alternations) {
    auto p = default_delay_estimator_params(default_platform<S>());
    p.Mbar.template head<3>() = (scale * J).cast<S>();
    p.accel_cutoff_Hz = S(0);
    p.base_actuator_tau_s = S(0);
    DelayEstimatorController<S, 3> c(p);
    aeromanip_test::RigidBodyPlant plant;
    plant.J = J.asDiagonal();
    plant.actuator_tau_s = 0;
    plant.R = rotation_from_euler_zyx(Eigen::Vector3d(0.05, 0, 0));
    InnerLoopReference<S, 3> ref;
    double sum = 0, prev_dtau = 0;
    S prev = S(0);
    *alternations = 0;
    for (int k = 0; k < 600; ++k) {
      InnerLoopMeasurement<S, 3> m;
      m.R_WB = plant.R.cast<S>();
      m.omega_B = plant.omega.cast<S>();
      aeromanip_test::AllocationGuard guard;
      const auto cmd = c.update(ref, m, S(1) / S(300));
      REQUIRE(guard.count() == 0);
      REQUIRE(cmd.torque_B_Nm.allFinite());
      const double dtau = static_cast<double>(cmd.torque_B_Nm.x() - prev);
      if (k >= 300) {
        sum += std::abs(dtau);
        if (dtau * prev_dtau < 0) ++*alternations;
      }
      prev_dtau = dtau;
      prev = cmd.torque_B_Nm.x();
      plant.step(cmd.torque_B_Nm.template cast<double>(), Eigen::Vector3d::Zero(), 1.0 / 300, 5);
    }
    *chatter = sum / 300;  // mean |torque increment| over the last second [N m per step]
  };
  double good = 0, bad = 0;
  int alt_good = 0, alt_bad = 0;
  run(0.8, &good, &alt_good);
  run(3.0, &bad, &alt_bad);
  using V3 = Eigen::Matrix<S, 3, 1>;
  REQUIRE(
      check_mbar_stability<S, 3>(V3((0.8 * J).cast<S>()), V3(J.cast<S>()), V3(J.cast<S>())).stable);
  REQUIRE_FALSE(
      check_mbar_stability<S, 3>(V3((3.0 * J).cast<S>()), V3(J.cast<S>()), V3(J.cast<S>())).stable);
  if (std::getenv("AEROMANIP_VERBOSE"))
    std::printf("chatter: Mbar 0.8J mean|dtau| %.3g N m (%d sign flips), Mbar 3J %.3g N m (%d)\n",
                good, alt_good, bad, alt_bad);
  REQUIRE(bad > 1.0);         // saturating torque flips: ~2 x limit per step
  REQUIRE(bad > 1e3 * good);  // the stable choice is quiet
  REQUIRE(alt_bad > 250);     // nearly every step of the last 300 flips sign
}

TEMPLATE_TEST_CASE("Lumped estimate tracks the true term of a coupled two-link arm", "[tde]", float,
                   double) {
  using S = TestType;
  // Bound (docs/inner_loop.md): with ZOH torque and no filter, Hhat(t_k) is the MEAN of
  // Hbar(t) = tau - Mbar q_dd(t) over the period (t_{k-L}, t_{k-L+1}], so
  //   |Hhat(t_k) - Hbar(t_k^-)| <= total variation of Hbar over [t_k - L, t_k]
  //                             <= L sup|dHbar/dt| + the jumps (I - Mbar M^-1) dtau.
  // The test measures that variation on a 20x finer grid and checks the bound at every step.
  for (const int L : {1, 3}) {
    aeromanip_test::TwoLinkPlant arm;
    arm.q = Eigen::Vector2d(-0.3, 0.6);
    // The arm is strongly coupled (M12 ~ M22): Mbar = diag(M) would give lambda_max(M^-1 Mbar)
    // ~ 13 (violently unstable). Scale the diagonal so that lambda_max = 0.8 at q = 0.
    const Eigen::Matrix2d M0 = arm.M(Eigen::Vector2d::Zero());
    const Eigen::Vector2d diag(M0(0, 0), M0(1, 1));
    const auto st = check_mbar_stability_coupled<double, 2>(diag, M0);
    REQUIRE_FALSE(st.stable);
    const Eigen::Vector2d Mbar = (0.8 / st.lambda_max) * diag;
    REQUIRE(check_mbar_stability_coupled<double, 2>(Mbar, M0).stable);
    using P = typename DelayEstimatorController<S, 2>::Params;
    P p;
    p.Mbar << S(0.02), S(0.02), S(0.035), static_cast<S>(Mbar(0)), static_cast<S>(Mbar(1));
    p.kp << S(100), S(100), S(25), S(144), S(144);
    p.kd << S(14), S(14), S(7), S(16.8), S(16.8);
    p.joint_torque_limit_Nm.setConstant(S(20));
    p.delay_steps = L;
    p.accel_cutoff_Hz = S(0);
    p.reference_cutoff_Hz = S(0);
    REQUIRE(p.valid());
    DelayEstimatorController<S, 2> c(p);
    const double dt = 1.0 / 300;
    const int sub = 20;
    Eigen::Vector2d tau_prev = Eigen::Vector2d::Zero();
    std::vector<double> variation;  // per control period, |dHbar| summed on the fine grid
    Eigen::Vector2d H_last = arm.lumped(tau_prev, Mbar);
    double max_err = 0, max_H = 0, worst_ratio = 0;
    int checked = 0;
    for (int k = 0; k < 900; ++k) {
      const double t = k * dt;
      InnerLoopReference<S, 2> ref;
      ref.theta_d << static_cast<S>(0.5 * std::sin(2 * kPi<double> * 0.8 * t)),
          static_cast<S>(0.8 * std::sin(2 * kPi<double> * 1.1 * t + 0.5));
      InnerLoopMeasurement<S, 2> m;
      m.theta = arm.q.cast<S>();
      m.theta_dot = arm.qd.cast<S>();
      aeromanip_test::AllocationGuard guard;
      const auto cmd = c.update(ref, m, static_cast<S>(dt));
      REQUIRE(guard.count() == 0);
      REQUIRE(cmd.valid);
      const Eigen::Vector2d H_true = arm.lumped(tau_prev, Mbar);  // Hbar(t_k^-)
      if (k >= L + 1) {
        double V = 0;
        for (int j = 0; j < L; ++j)
          V += variation[variation.size() - 1 - static_cast<std::size_t>(j)];
        const Eigen::Vector2d H_hat =
            c.lumped_estimate().template tail<2>().template cast<double>();
        const double err = (H_hat - H_true).cwiseAbs().maxCoeff();
        // Round-off: float carries ~1e-7 relative on torques of ~1 N m and on rate differences
        // divided by dt (~1e-7 * 10 rad/s / 3.3e-3 s * Mbar ~ 1e-5 N m): allow 1e-4 in float.
        const double slack = std::is_same<S, float>::value ? 2e-4 : 1e-9;
        REQUIRE(err <= V + slack);
        max_err = std::max(max_err, err);
        max_H = std::max(max_H, H_true.cwiseAbs().maxCoeff());
        if (V > 1e-3) worst_ratio = std::max(worst_ratio, err / V);
        ++checked;
      }
      // Advance the plant on the fine grid, recording the variation of Hbar (incl. the jump
      // when the new torque switches in at t_k).
      const Eigen::Vector2d tau = cmd.joint_torque_Nm.template cast<double>();
      double var = (arm.lumped(tau, Mbar) - H_last).cwiseAbs().maxCoeff();
      H_last = arm.lumped(tau, Mbar);
      for (int s = 0; s < sub; ++s) {
        arm.substep(tau, dt / sub);
        const Eigen::Vector2d H = arm.lumped(tau, Mbar);
        var += (H - H_last).cwiseAbs().maxCoeff();
        H_last = H;
      }
      variation.push_back(var);
      tau_prev = tau;
    }
    if (std::getenv("AEROMANIP_VERBOSE"))
      std::printf(
          "two-link L=%d: max |Hhat - Hbar| %.4g N m, max |Hbar| %.4g N m, worst err/bound %.3f\n",
          L, max_err, max_H, worst_ratio);
    REQUIRE(checked > 800);
    REQUIRE(max_H > 0.2);                              // gravity and coupling are really exercised
    REQUIRE(max_err < (L == 1 ? 0.02 : 0.4) * max_H);  // measured 0.004 and 0.29
  }
}

TEMPLATE_TEST_CASE("Estimator controller: yaw wrap, start-up, gimbal lock", "[tde]", float,
                   double) {
  using S = TestType;
  auto p = default_delay_estimator_params(default_platform<S>());
  DelayEstimatorController<S, 3> c(p);
  InnerLoopReference<S, 3> ref;
  InnerLoopMeasurement<S, 3> meas;
  const S dt = S(1) / S(300);
  SECTION("start-up: no estimate until a pair exists") {
    const auto c0 = c.update(ref, meas, dt);
    REQUIRE(c0.status == InnerLoopStatus::kStarting);
    REQUIRE(c.lumped_estimate().isZero());
    c.update(ref, meas, dt);
    REQUIRE(c.update(ref, meas, dt).status == InnerLoopStatus::kOk);
  }
  SECTION("yaw error is wrapped: the short way round") {
    ref.R_WB_d = rotation_from_euler_zyx(Vector3<S>(0, 0, kPi<S> - S(0.05)));
    meas.R_WB = rotation_from_euler_zyx(Vector3<S>(0, 0, -kPi<S> + S(0.05)));
    const auto out = c.update(ref, meas, dt);
    // e_yaw = wrap(-pi + 0.05 - (pi - 0.05)) = +0.1: torque -Mbar Kp 0.1 (turn through -pi).
    REQUIRE(out.torque_B_Nm.z() < S(0));
    REQUIRE(out.torque_B_Nm.z() == Approx(-p.Mbar(2) * p.kp(2) * S(0.1)).epsilon(S(1e-3)));
  }
  SECTION("pitch at gimbal lock: finite, flagged degenerate") {
    meas.R_WB = rotation_from_euler_zyx(Vector3<S>(S(0.2), kPi<S> / S(2), S(0.1)));
    meas.omega_B = Vector3<S>(S(0.1), S(0.2), S(0.3));
    for (int k = 0; k < 5; ++k) {
      aeromanip_test::AllocationGuard guard;
      const auto out = c.update(ref, meas, dt);
      REQUIRE(guard.count() == 0);
      REQUIRE(out.degenerate);
      REQUIRE(out.torque_B_Nm.allFinite());
      REQUIRE(out.valid);
    }
  }
  SECTION("invalid parameters are caught at configuration time") {
    auto q = p;
    q.delay_steps = 0;
    REQUIRE_FALSE(q.valid());
    q = p;
    q.Mbar(4) = S(-1);
    REQUIRE_FALSE(q.valid());
    q = p;
    q.accel_cutoff_Hz = S(1000);  // above Nyquist at 300 Hz
    REQUIRE_FALSE(q.valid());
  }
}
