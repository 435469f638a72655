// Closed-loop evidence for the three inner loops (control/delay_estimator_controller.hpp,
// control/pid.hpp, control/indi.hpp) on the rigid-body plant of plants.hpp: the interface check,
// disturbance and inertia-mismatch rejection (estimator vs PID with the same Kp/Kd), defaults
// that fly, bad-input behaviour, bit-identical replay after reset(), no heap in update().
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "plants.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::Vec3d;

static_assert(is_inner_loop_v<DelayEstimatorController<float, 3>>, "estimator controller");
static_assert(is_inner_loop_v<DelayEstimatorController<double, 2>>, "estimator controller N=2");
static_assert(is_inner_loop_v<CascadedPidController<float, 3>>, "PID");
static_assert(is_inner_loop_v<IndiController<double, 3>>, "INDI");
static_assert(!is_inner_loop_v<JointPid<double, 3>>, "a joint PID alone is not an inner loop");
static_assert(!is_inner_loop_v<int>, "trait rejects non-controllers");

namespace {

bool verbose() { return std::getenv("AEROMANIP_VERBOSE") != nullptr; }

struct Scenario {
  double duration_s = 3.0;
  double dt_s = 1.0 / 300.0;
  int substeps = 5;
  double inertia_scale = 2.0;  ///< true inertia / nominal (the controllers' model)
  Vec3d d_const = Vec3d::Zero();
  Vec3d d_amp = Vec3d::Zero();
  double d_freq_Hz = 0;
  Vec3d dj_const = Vec3d::Zero();
  Vec3d rpy_d = Vec3d(-0.1, 0.1, 0.3);
  Vec3d theta_d = Vec3d(0.3, -0.5, 0.2);
  Vec3d rpy0 = Vec3d::Zero();
  int nan_step = -1;  ///< inject a NaN measurement at this step
};

struct Metrics {
  double rms_att_rad = 0;  ///< geodesic attitude error, RMS over the whole run
  double rms_joint_rad = 0;
  double rms_att_late_rad = 0;  ///< RMS over t >= 2.25 s (onset transient over)
  double rms_joint_late_rad = 0;
  double final_att_rad = 0;
  double max_torque_Nm = 0;
  bool all_finite = true;
  bool any_invalid = false;
  std::uint64_t allocations = 0;
  std::vector<double> trace;  ///< torque_B x per step (for replay checks)
};

template <typename Ctrl>
Metrics run(Ctrl& ctrl, const Scenario& sc) {
  using S = typename Ctrl::Scalar;
  const auto plat = default_platform<double>();
  const auto nom = nominal_inertia_diagonal(plat);
  aeromanip_test::RigidBodyPlant plant;
  plant.J = (sc.inertia_scale * nom.head<3>()).asDiagonal();
  plant.Mj = sc.inertia_scale * nom.tail<3>();
  plant.actuator_tau_s = plat.rotor.tau_up_s;
  plant.R = rotation_from_euler_zyx(sc.rpy0);
  const Vec3d dc = sc.d_const, da = sc.d_amp, djc = sc.dj_const;
  const double w = 2 * kPi<double> * sc.d_freq_Hz;
  // Disturbances switch on smoothly between 0.25 s and 0.5 s (after the controllers' start-up),
  // so every controller meets the same onset.
  const auto onset = [](double t) {
    const double x = std::min(1.0, std::max(0.0, (t - 0.25) / 0.25));
    return x * x * (3 - 2 * x);
  };
  plant.disturbance_B_Nm = [dc, da, w, onset](double t) -> Vec3d {
    return onset(t) * Vec3d(dc + Vec3d(da.x() * std::sin(w * t), da.y() * std::sin(1.3 * w * t + 1),
                                       da.z() * std::sin(0.7 * w * t + 2)));
  };
  plant.joint_disturbance_Nm = [djc, onset](double t) -> Vec3d { return onset(t) * djc; };
  InnerLoopReference<S, 3> ref;
  const Matrix3<double> R_d = rotation_from_euler_zyx(sc.rpy_d);
  ref.R_WB_d = R_d.cast<S>();
  ref.theta_d = sc.theta_d.cast<S>();
  Metrics m;
  const int steps = static_cast<int>(sc.duration_s / sc.dt_s);
  double sa = 0, sj = 0, sal = 0, sjl = 0;
  int late = 0;
  for (int k = 0; k < steps; ++k) {
    InnerLoopMeasurement<S, 3> meas;
    meas.R_WB = plant.R.cast<S>();
    meas.omega_B = plant.omega.cast<S>();
    meas.theta = plant.theta.cast<S>();
    meas.theta_dot = plant.theta_dot.cast<S>();
    if (k == sc.nan_step) meas.omega_B(1) = std::numeric_limits<S>::quiet_NaN();
    aeromanip_test::AllocationGuard guard;
    const auto c = ctrl.update(ref, meas, static_cast<S>(sc.dt_s));
    m.allocations += guard.count();
    m.all_finite = m.all_finite && c.torque_B_Nm.allFinite() && c.joint_torque_Nm.allFinite();
    m.any_invalid = m.any_invalid || !c.valid;
    m.max_torque_Nm =
        std::max(m.max_torque_Nm, static_cast<double>(c.torque_B_Nm.cwiseAbs().maxCoeff()));
    m.trace.push_back(static_cast<double>(c.torque_B_Nm.x()));
    plant.step(c.torque_B_Nm.template cast<double>(), c.joint_torque_Nm.template cast<double>(),
               sc.dt_s, sc.substeps);
    const double ea = geodesic_angle(plant.R, R_d);
    const double ej = (plant.theta - sc.theta_d).norm();
    sa += ea * ea;
    sj += ej * ej;
    if (plant.t >= 2.25) {
      sal += ea * ea;
      sjl += ej * ej;
      ++late;
    }
  }
  m.rms_att_late_rad = std::sqrt(sal / std::max(1, late));
  m.rms_joint_late_rad = std::sqrt(sjl / std::max(1, late));
  m.rms_att_rad = std::sqrt(sa / steps);
  m.rms_joint_rad = std::sqrt(sj / steps);
  m.final_att_rad = geodesic_angle(plant.R, R_d);
  return m;
}

template <typename S>
struct Controllers {
  InnerLoopTuning<S> tuning;
  PlatformParams<S, 3> plat = default_platform<S>();
  DelayEstimatorController<S, 3> tde{default_delay_estimator_params(plat, tuning)};
  CascadedPidController<S, 3> pid{default_pid_params(plat, tuning)};
  IndiController<S, 3> indi{default_indi_params(plat, tuning)};
};

// The literal-paper variant: tau(t - L) is the raw saturated command (no actuator model).
template <typename S>
Metrics run_command_feedback_variant(const Scenario& sc) {
  auto p = default_delay_estimator_params(default_platform<S>());
  p.base_actuator_tau_s = S(0);
  DelayEstimatorController<S, 3> c(p);
  return run(c, sc);
}

void report_variant(const Metrics& v) {
  if (!verbose()) return;
  std::printf(
      "%-40s  TDE, command fed back (no actuator model): RMS %8.3f mrad, t>=2.25s %8.3f mrad, "
      "final %8.4f mrad\n",
      "", 1e3 * v.rms_att_rad, 1e3 * v.rms_att_late_rad, 1e3 * v.final_att_rad);
}

void report(const char* name, const Metrics& a, const Metrics& b, const Metrics& c) {
  if (!verbose()) return;
  std::printf(
      "%-40s RMS att [mrad]  TDE %8.3f  PID %8.3f  INDI %8.3f | joint TDE %7.3f PID %7.3f INDI "
      "%7.3f\n",
      name, 1e3 * a.rms_att_rad, 1e3 * b.rms_att_rad, 1e3 * c.rms_att_rad, 1e3 * a.rms_joint_rad,
      1e3 * b.rms_joint_rad, 1e3 * c.rms_joint_rad);
  std::printf(
      "%-40s  t>=2.25s [mrad]  TDE %8.3f  PID %8.3f  INDI %8.3f | joint TDE %7.3f PID %7.3f INDI "
      "%7.3f\n",
      "", 1e3 * a.rms_att_late_rad, 1e3 * b.rms_att_late_rad, 1e3 * c.rms_att_late_rad,
      1e3 * a.rms_joint_late_rad, 1e3 * b.rms_joint_late_rad, 1e3 * c.rms_joint_late_rad);
}

}  // namespace

TEMPLATE_TEST_CASE("Default gains fly the nominal plant (all three loops)", "[inner_loop]", float,
                   double) {
  using S = TestType;
  Controllers<S> c;
  REQUIRE(c.tuning.valid());
  REQUIRE(c.tde.params().valid());
  REQUIRE(c.pid.params().valid());
  REQUIRE(c.indi.params().valid());
  Scenario sc;
  sc.inertia_scale = 1.0;
  sc.rpy0 = Vec3d(0.2, -0.15, -0.3);  // 0.2 rad roll, 0.6 rad yaw away from the reference
  const auto a = run(c.tde, sc), b = run(c.pid, sc), d = run(c.indi, sc);
  report("nominal step", a, b, d);
  if (verbose()) report_variant(run_command_feedback_variant<S>(sc));
  if (verbose())
    std::printf("final att error [mrad]: TDE %.4f PID %.4f INDI %.4f\n", 1e3 * a.final_att_rad,
                1e3 * b.final_att_rad, 1e3 * d.final_att_rad);
  for (const Metrics* m : {&a, &b, &d}) {
    REQUIRE(m->all_finite);
    REQUIRE_FALSE(m->any_invalid);
    REQUIRE(m->allocations == 0);
    // wn >= 5 rad/s, zeta 0.7: settled within 3 s. The PID's integrators (wound up during the
    // 0.6 rad step) leave a few mrad tail (measured 3.9 mrad; TDE/INDI ~0.005 mrad).
    REQUIRE(m->final_att_rad < 5e-3);
  }
}

TEMPLATE_TEST_CASE("Estimator controller rejects disturbances and 2x inertia far better than PID",
                   "[inner_loop][evidence]", float, double) {
  using S = TestType;
  SECTION("constant disturbance torque, inertia 2x nominal") {
    Controllers<S> c;
    Scenario sc;
    sc.rpy0 = sc.rpy_d;  // regulation at the reference: the error is the disturbance's doing
    sc.theta_d = Vec3d::Zero();
    sc.d_const = Vec3d(0.4, -0.3, 0.08);
    sc.dj_const = Vec3d(-0.4, 0.2, 0.01);  // gravity-like joint loads
    const auto a = run(c.tde, sc), b = run(c.pid, sc), d = run(c.indi, sc);
    report("constant disturbance, J x2", a, b, d);
    if (verbose()) report_variant(run_command_feedback_variant<S>(sc));
    REQUIRE(a.allocations == 0);
    REQUIRE(b.allocations == 0);
    // Floors below the measured ratios (docs/inner_loop.md), same in float and double. Whole
    // run: the onset transient is limited by the 35 ms rotor lag for every controller and, for
    // the estimator, by the shared 8 Hz acceleration filter (measured 2.7x whole-run; 4.5x
    // with the 15 Hz filter, which chatters on the coupled plant with the real sensor suite).
    REQUIRE(b.rms_att_rad > 2.5 * a.rms_att_rad);
    REQUIRE(b.rms_joint_rad > 5 * a.rms_joint_rad);  // measured 7.7x with the 8 Hz filter
    // After the onset the estimate has converged: steady rejection (measured with the 8 Hz
    // filter: base 1.57x, joints > 1000x; 4.5x with a 15 Hz filter. The base tail is
    // the slower closed-loop pole the 2x inertia leaves through the rotor lag and the filter,
    // docs/inner_loop.md).
    REQUIRE(b.rms_att_late_rad > 1.3 * a.rms_att_late_rad);
    REQUIRE(b.rms_joint_late_rad > 100 * a.rms_joint_late_rad);
  }
  SECTION("time-varying disturbance torque, inertia 2x nominal") {
    Controllers<S> c;
    Scenario sc;
    sc.rpy0 = sc.rpy_d;
    sc.theta_d = Vec3d::Zero();
    sc.d_amp = Vec3d(0.5, 0.5, 0.1);
    sc.d_freq_Hz = 0.5;
    const auto a = run(c.tde, sc), b = run(c.pid, sc), d = run(c.indi, sc);
    report("sinusoidal disturbance 0.35-0.65 Hz, J x2", a, b, d);
    if (verbose()) report_variant(run_command_feedback_variant<S>(sc));
    REQUIRE(b.rms_att_rad > 3 * a.rms_att_rad);
    REQUIRE(b.rms_att_late_rad > 4 * a.rms_att_late_rad);  // measured 5.9x
  }
}

TEMPLATE_TEST_CASE("Inner loops: bad input, dt faults, recovery", "[inner_loop]", float, double) {
  using S = TestType;
  Controllers<S> c;
  InnerLoopReference<S, 3> ref;
  InnerLoopMeasurement<S, 3> meas;
  const S dt = S(1) / S(300);
  const auto check_all = [&](auto& ctrl) {
    ctrl.reset();
    for (int k = 0; k < 10; ++k) ctrl.update(ref, meas, dt);
    const auto good = ctrl.update(ref, meas, dt);
    REQUIRE(good.valid);
    REQUIRE(good.status == InnerLoopStatus::kOk);
    auto bad = meas;
    bad.R_WB(0, 0) = std::numeric_limits<S>::quiet_NaN();
    aeromanip_test::AllocationGuard guard;
    const auto held = ctrl.update(ref, bad, dt);
    REQUIRE(guard.count() == 0);
    REQUIRE_FALSE(held.valid);
    REQUIRE(held.status == InnerLoopStatus::kBadInput);
    REQUIRE(held.torque_B_Nm == good.torque_B_Nm);
    const auto z = ctrl.update(ref, meas, S(0));
    REQUIRE_FALSE(z.valid);
    REQUIRE(z.status == InnerLoopStatus::kBadDt);
    REQUIRE(ctrl.update(ref, meas, -dt).status == InnerLoopStatus::kBadDt);
    REQUIRE(ctrl.update(ref, meas, std::numeric_limits<S>::infinity()).status ==
            InnerLoopStatus::kBadDt);
    const auto jump = ctrl.update(ref, meas, S(1));
    REQUIRE(jump.valid);
    REQUIRE(jump.status == InnerLoopStatus::kTimeJump);
    REQUIRE(jump.torque_B_Nm.allFinite());
    InnerLoopStatus st = InnerLoopStatus::kStarting;
    for (int k = 0; k < 5; ++k) st = ctrl.update(ref, meas, dt).status;
    REQUIRE(st == InnerLoopStatus::kOk);
  };
  check_all(c.tde);
  check_all(c.pid);
  check_all(c.indi);

  SECTION("a NaN gyro sample mid-flight is survived") {
    Scenario sc;
    sc.inertia_scale = 1.0;
    sc.rpy0 = Vec3d(0.2, 0, 0);
    sc.nan_step = 200;
    for (int i = 0; i < 3; ++i) {
      const Metrics m = i == 0 ? run(c.tde, sc) : (i == 1 ? run(c.pid, sc) : run(c.indi, sc));
      REQUIRE(m.all_finite);
      REQUIRE(m.any_invalid);
      REQUIRE(m.final_att_rad < 5e-3);
    }
  }
}

TEMPLATE_TEST_CASE("reset() gives bit-identical replays", "[inner_loop]", float, double) {
  using S = TestType;
  Controllers<S> c;
  Scenario sc;
  sc.duration_s = 1.0;
  sc.d_amp = Vec3d(0.3, 0.2, 0.05);
  sc.d_freq_Hz = 2;
  sc.rpy0 = Vec3d(0.1, 0.1, 0.1);
  const auto replay = [&](auto& ctrl) {
    ctrl.reset();
    const auto a = run(ctrl, sc);
    ctrl.reset();
    const auto b = run(ctrl, sc);
    REQUIRE(a.trace.size() == b.trace.size());
    REQUIRE(std::memcmp(a.trace.data(), b.trace.data(), a.trace.size() * sizeof(double)) == 0);
  };
  replay(c.tde);
  replay(c.pid);
  replay(c.indi);
}

TEMPLATE_TEST_CASE("Zero heap allocations on the whole inner-loop path (counting allocator)",
                   "[inner_loop][alloc]", float, double) {
  using S = TestType;
  if (!aeromanip_test::allocation_counting_enabled()) {
    WARN("allocation counting disabled in this build (sanitizer)");
    return;
  }
  {
    // Positive control: the counter does see a heap allocation on this thread.
    aeromanip_test::AllocationGuard probe;
    std::vector<double> v(16, 1.0);
    REQUIRE(probe.count() > 0);
    REQUIRE(v.size() == 16);
  }
  Controllers<S> c;
  const auto plat = default_platform<S>();
  MellingerParams<S> mp;
  mp.mass_kg = plat.total_mass_kg();
  QuadXAllocator<S> alloc(allocator_params_from_platform(plat));
  FirstOrderMotors<S, 4> motors(motor_params_from_platform(plat));
  InnerLoopReference<S, 3> ref;
  InnerLoopMeasurement<S, 3> meas;
  aeromanip_test::rng(41);
  std::uint64_t total = 0;
  for (int k = 0; k < 300; ++k) {
    const Vector3<S> a_d = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    meas.R_WB = aeromanip_test::random_quaternion<S>().toRotationMatrix();
    meas.omega_B = aeromanip_test::uniform_vector<S, 3>(S(-1), S(1));
    if (k == 100) meas.omega_B(0) = std::numeric_limits<S>::quiet_NaN();  // bad-input path too
    aeromanip_test::AllocationGuard guard;
    const auto d = mellinger_decompose(a_d, S(0.1), mp);
    ref.R_WB_d = d.R_WB_d;
    const auto c1 = c.tde.update(ref, meas, S(1) / S(300));
    const auto c2 = c.pid.update(ref, meas, S(1) / S(300));
    const auto c3 = c.indi.update(ref, meas, S(1) / S(300));
    Eigen::Matrix<S, 4, 1> w;
    w << d.thrust_N, c1.torque_B_Nm;
    const auto& r = alloc.allocate(w);
    motors.step(r.thrust_N, S(1) / S(300));
    total += guard.count();
    REQUIRE((c2.torque_B_Nm.allFinite() && c3.torque_B_Nm.allFinite()));
  }
  REQUIRE(total == 0);
}
