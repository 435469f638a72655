// Closed-loop flights: the composed flight controller (pipeline/) with each inner loop flies the
// coupled multibody plant with its sensors (sim::Environment), driven by the model-based outer
// loop (pipeline/model_based_outer_loop.hpp; the trained policy is not needed here). Bounds are
// set well above the measured values (docs/pipeline.md) and well below what a broken wiring
// gives: a wrong sign anywhere in the chain (thrust axis, torque frame, joint direction, action
// decoding) diverges within a second, a wrong rate gating leaves the gripper metres away.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "aeromanip/sim/environment.hpp"
#include "aeromanip/sim/flight_measurement.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace aeromanip;

struct FlightStats {
  bool finite = true;
  double tilt_max_deg = 0;
  double ee_final_m = 0;       ///< rms over the last second
  double ori_final_deg = 0;    ///< rms over the last second
  double joint_err_final = 0;  ///< rms |theta - theta_d| over the last second [rad]
  std::uint64_t allocations = 0;
  std::vector<Eigen::Vector3d> ee_path;  ///< true gripper position every 0.1 s
};

struct Goal {
  double t_s;
  Eigen::Vector3d p;
  Eigen::Vector3d rpy;
};

// Flies `goals` (each active from its t_s) for duration_s; optional grasp/release times.
template <typename S, typename Inner>
FlightStats fly(std::uint64_t seed, bool randomize, const std::vector<Goal>& goals,
                double duration_s, double payload_kg = 0, double grasp_s = -1,
                double release_s = -1) {
  using Outer = ModelBasedOuterLoop<S, 3>;
  using Pipe = FlightController<Inner, Outer>;
  // The plant is the world: always double. The controller runs in S; measurements and commands
  // are cast at the interface, as they would be on a float flight controller.
  const auto plat = default_platform<S>();
  sim::PlantParams<double, 3> pp;
  pp.platform = default_platform<double>();
  pp.randomization.enabled = randomize;
  pp.randomization.payload_at_reset = false;
  pp.randomization.position_half_range_m = Eigen::Vector3d(0.3, 0.3, 0.2);
  pp.randomization.roll_pitch_half_range_rad = 0.1;
  pp.randomization.yaw_half_range_rad = 0.3;
  pp.randomization.velocity_half_range_m_s = 0.2;
  pp.randomization.rate_half_range_rad_s = 0.2;
  pp.randomization.joint_range_fraction = 0.1;
  pp.randomization.joint_rate_half_range_rad_s = 0.1;
  REQUIRE(pp.validate() == nullptr);
  sim::Environment<double, 3> env(pp, sim::SensorParams<double>());
  env.reset(seed);
  typename Outer::Params op;
  op.arm = plat.arm;
  op.action = default_action_params(plat.arm);
  REQUIRE(op.validate() == nullptr);
  Outer outer(op);
  const auto params = Pipe::default_params(plat);
  REQUIRE(params.validate() == nullptr);
  Pipe pipe(params, outer);
  pipe.arm();
  FlightStats st;
  const double dt = 1.0 / 300.0;
  const int ticks = static_cast<int>(duration_s / dt);
  int n_final = 0;
  bool grasped = false, released = false;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    std::size_t g = 0;
    while (g + 1 < goals.size() && t >= goals[g + 1].t_s) ++g;
    if (!grasped && grasp_s >= 0 && t >= grasp_s) {
      REQUIRE(env.plant().grasp(payload_kg));
      grasped = true;
    }
    if (!released && release_s >= 0 && t >= release_s) {
      env.plant().release();
      released = true;
    }
    const SE3<S> T_WG = goal_from_position_rpy<S>(goals[g].p.cast<S>(), goals[g].rpy.cast<S>());
    const SE3<double> T_WG_d = goal_from_position_rpy<double>(goals[g].p, goals[g].rpy);
    const FlightMeasurement<S, 3> m =
        sim::measurement_from_readings(env.readings()).template cast<S>();
    aeromanip_test::AllocationGuard guard;
    const auto& out = pipe.step(m, T_WG);
    st.allocations += guard.count();
    st.finite = st.finite && out.rotor_thrust_N.allFinite() && out.joint_torque_Nm.allFinite() &&
                out.motor_command.allFinite();
    env.step(out.rotor_thrust_N.template cast<double>(),
             out.joint_torque_Nm.template cast<double>());
    const auto& x = env.plant().state();
    if (!x.finite()) {
      st.finite = false;
      break;
    }
    if (k % 30 == 0) st.ee_path.push_back(env.plant().end_effector_pose().translation());
    const double tilt = std::acos(std::min(1.0, double(x.q_WB.toRotationMatrix()(2, 2))));
    st.tilt_max_deg = std::max(st.tilt_max_deg, tilt * 180 / kPi<double>);
    if (t >= duration_s - 1.0) {
      const SE3<double> T_WE = env.plant().end_effector_pose();
      const double e = (T_WE.translation() - T_WG_d.translation()).norm();
      const double o = geodesic_angle(Eigen::Quaterniond(T_WE.rotation()),
                                      Eigen::Quaterniond(T_WG_d.rotation()));
      const double j = (x.q - pipe.telemetry().reference.theta_d.template cast<double>()).norm();
      st.ee_final_m += e * e;
      st.ori_final_deg += o * o;
      st.joint_err_final += j * j;
      ++n_final;
    }
  }
  if (n_final > 0) {
    st.ee_final_m = std::sqrt(st.ee_final_m / n_final);
    st.ori_final_deg = std::sqrt(st.ori_final_deg / n_final) * 180 / kPi<double>;
    st.joint_err_final = std::sqrt(st.joint_err_final / n_final);
  }
  return st;
}

void report(const char* what, const FlightStats& s) {
  if (std::getenv("AEROMANIP_VERBOSE"))
    std::printf("%-40s ee %.2f cm ori %.2f deg joints %.3f rad tilt max %.1f deg\n", what,
                100 * s.ee_final_m, s.ori_final_deg, s.joint_err_final, s.tilt_max_deg);
}

const std::vector<Goal> kHover = {{0, {0.45, 0.0, 1.25}, {0, 0, 0}}};
const std::vector<Goal> kSteps = {{0, {0.45, 0.0, 1.25}, {0, 0, 0}},
                                  {3, {-0.1, 0.5, 1.45}, {-0.26, 0.35, 0.7}},
                                  {7, {0.3, -0.3, 1.1}, {0.2, -0.3, -0.5}}};

}  // namespace

TEMPLATE_TEST_CASE("Closed loop on the coupled plant: hover and step goals", "[integration]",
                   (DelayEstimatorController<double, 3>), (IndiController<double, 3>),
                   (CascadedPidController<double, 3>), (DelayEstimatorController<float, 3>)) {
  using Inner = TestType;
  using S = typename Inner::Scalar;
  SECTION("hover at a gripper goal") {
    const auto s = fly<S, Inner>(1, false, kHover, 5.0);
    report("hover", s);
    REQUIRE(s.finite);
    REQUIRE(s.allocations == 0);
    REQUIRE(s.tilt_max_deg < 30);
    REQUIRE(s.ee_final_m < 0.06);  // measured 1.2-4 cm
    REQUIRE(s.ori_final_deg < 5);  // measured 0.6-1.6 deg
  }
  SECTION("three step goals in position and orientation (the arm through its range)") {
    const auto s = fly<S, Inner>(2, false, kSteps, 11.0);
    report("steps", s);
    REQUIRE(s.finite);
    REQUIRE(s.tilt_max_deg < 35);
    REQUIRE(s.ee_final_m < 0.15);
    REQUIRE(s.ori_final_deg < 10);
  }
}

TEMPLATE_TEST_CASE("Closed loop: a payload grasped and released in flight", "[integration]",
                   (DelayEstimatorController<double, 3>), (IndiController<double, 3>),
                   (CascadedPidController<double, 3>)) {
  using Inner = TestType;
  using S = typename Inner::Scalar;
  // 0.4 kg grasped at 2 s while holding the goal, released at 6 s; the last second (t >= 12 s)
  // is back to the empty arm (the outer loop's integral, wound up by the payload, needs a few
  // seconds to unwind: ~10 cm remain 4 s after the release).
  const auto s = fly<S, Inner>(3, false, kHover, 13.0, 0.4, 2.0, 6.0);
  report("grasp/release", s);
  REQUIRE(s.finite);
  REQUIRE(s.tilt_max_deg < 35);
  REQUIRE(s.ee_final_m < 0.08);
  REQUIRE(s.ori_final_deg < 6);
}

TEMPLATE_TEST_CASE("Closed loop over randomised plants (the paper's domain randomisation)",
                   "[integration][randomized]", (DelayEstimatorController<double, 3>),
                   (IndiController<double, 3>), (CascadedPidController<double, 3>)) {
  using Inner = TestType;
  using S = typename Inner::Scalar;
  int converged = 0;
  const int trials = 8;
  for (int seed = 100; seed < 100 + trials; ++seed) {
    const auto s = fly<S, Inner>(std::uint64_t(seed), true, kHover, 6.0);
    REQUIRE(s.finite);
    REQUIRE(s.tilt_max_deg < 45);
    if (s.ee_final_m < 0.08 && s.ori_final_deg < 8) ++converged;
  }
  if (std::getenv("AEROMANIP_VERBOSE")) std::printf("randomised: %d of %d\n", converged, trials);
  REQUIRE(converged >= trials - 1);
}

#include <cfenv>

TEST_CASE("Closed loop with floating-point exceptions trapped", "[integration][fpe]") {
  // Invalid operations, division by zero and overflow raise SIGFPE from the first instruction
  // that produces them, so any NaN or Inf the library itself creates on the control path (or in
  // the plant) kills the test where it is born. Sensors, randomisation, grasp and release on.
#if defined(__GLIBC__) && (defined(__x86_64__) || defined(__aarch64__))
  std::feclearexcept(FE_ALL_EXCEPT);
  const int previous = feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const auto a = fly<double, DelayEstimatorController<double, 3>>(5, true, kSteps, 8.0, 0.3, 2, 5);
  const auto b = fly<float, IndiController<float, 3>>(6, true, kSteps, 8.0, 0.3, 2, 5);
  const auto c = fly<double, CascadedPidController<double, 3>>(7, true, kSteps, 8.0, 0.3, 2, 5);
  fedisableexcept(FE_ALL_EXCEPT);
  feenableexcept(previous);
  REQUIRE(a.finite);
  REQUIRE(b.finite);
  REQUIRE(c.finite);
#else
  WARN("feenableexcept is glibc-only: not checked on this platform");
#endif
}

TEST_CASE("The whole stack in float against double over a closed-loop flight",
          "[integration][float]") {
  // Same seed, same double plant and sensor noise, the controller in float vs double (scenario:
  // sensors on, randomised plant, steps, grasp and release). The only difference is the
  // controller's round-off (1e-7 relative, through the observation, the estimator's
  // differences of measured rates and the mixer), which the closed loop propagates through its
  // stable dynamics. Bound from the measurement (docs/pipeline.md).
  const auto d = fly<double, DelayEstimatorController<double, 3>>(9, true, kSteps, 11.0, 0.3, 2, 5);
  const auto f = fly<float, DelayEstimatorController<float, 3>>(9, true, kSteps, 11.0, 0.3, 2, 5);
  report("double", d);
  report("float", f);
  REQUIRE(d.finite);
  REQUIRE(f.finite);
  REQUIRE(d.ee_path.size() == f.ee_path.size());
  double worst = 0;
  for (std::size_t i = 0; i < d.ee_path.size(); ++i)
    worst = std::max(worst, (d.ee_path[i] - f.ee_path[i]).norm());
  if (std::getenv("AEROMANIP_VERBOSE"))
    std::printf("float vs double: largest gripper position difference %.3g m\n", worst);
  REQUIRE(worst < 0.005);  // measured 1.45 mm
  REQUIRE(std::abs(f.ee_final_m - d.ee_final_m) < 0.01);
}
