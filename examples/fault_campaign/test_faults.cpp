// The fault_campaign's faults perturb exactly what docs/faults.md says they do, on exactly the
// ticks it says, both on synthetic inputs (FaultInjector, CampaignPolicy alone) and in closed-loop
// flights (flight.hpp with the model-based outer loop, which needs no trained policy): the NaN
// burst is flagged by the controller, which keeps its commands finite and inside the limits; the
// command check and the recovery metric find what they are meant to find.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "faults.hpp"
#include "flight.hpp"

namespace {

using namespace fault_campaign;
using aeromanip::FlightFlag;
using Tde = aeromanip::DelayEstimatorController<float, 3>;

constexpr double kRate = 300.0;
constexpr long kInject = 900;  // t = 3 s

/// A measurement that differs in every field from tick to tick.
Measurement synthetic(long k) {
  Measurement m;
  const float t = float(k) / float(kRate);
  m.p_WB = aeromanip::Vector3<float>(t, 2 * t, 1 + t);
  m.q_WB = aeromanip::Quaternion<float>(Eigen::AngleAxisf(0.1f * t, Eigen::Vector3f::UnitZ()));
  m.v_WB = aeromanip::Vector3<float>(1 + t, t, -t);
  m.omega_B = aeromanip::Vector3<float>(t, -t, 0.5f * t);
  m.theta_rad = JointVector(0.3f + t, -0.2f * t, 0.1f * t);
  m.theta_dot_rad_s = JointVector(t, 2 * t, 3 * t);
  return m;
}

bool same(const Measurement& a, const Measurement& b) {
  return a.p_WB == b.p_WB && a.q_WB.coeffs() == b.q_WB.coeffs() && a.v_WB == b.v_WB &&
         a.omega_B == b.omega_B && a.theta_rad == b.theta_rad &&
         a.theta_dot_rad_s == b.theta_dot_rad_s && a.valid == b.valid;
}

bool all_nan(const Measurement& m) {
  return m.p_WB.array().isNaN().all() && m.q_WB.coeffs().array().isNaN().all() &&
         m.v_WB.array().isNaN().all() && m.omega_B.array().isNaN().all() &&
         m.theta_rad.array().isNaN().all() && m.theta_dot_rad_s.array().isNaN().all();
}

FaultInjector injector(FaultKind k, std::uint64_t seed = 1) {
  return FaultInjector(k, FaultParams(), kInject, kRate, aeromanip::sim::SensorParams<float>(),
                       seed);
}

/// The reach task narrowed to what the model-based outer loop flies reliably (its initial states
/// and goals as in tests/integration/test_closed_loop.cpp); the payload is still drawn.
FlightConfig gentle() {
  FlightConfig c;
  auto& r = c.task.plant.randomization;
  r.position_half_range_m = Eigen::Vector3f(0.3f, 0.3f, 0.2f);
  r.roll_pitch_half_range_rad = 0.1f;
  r.yaw_half_range_rad = 0.3f;
  r.velocity_half_range_m_s = 0.2f;
  r.rate_half_range_rad_s = 0.2f;
  r.joint_range_fraction = 0.1f;
  r.joint_rate_half_range_rad_s = 0.1f;
  c.task.goal.position_min_m = Eigen::Vector3f(0.2f, -0.3f, 1.0f);
  c.task.goal.position_max_m = Eigen::Vector3f(0.6f, 0.3f, 1.4f);
  c.task.goal.roll_pitch_max_rad = 0.2f;
  c.task.goal.yaw_max_rad = 0.5f;
  REQUIRE(c.validate() == nullptr);
  return c;
}

aeromanip::ModelBasedOuterLoop<float, 3> model_based_outer_loop() {
  aeromanip::ModelBasedOuterLoop<float, 3>::Params p;
  p.arm = reach_params().plant.platform.arm;
  p.action = aeromanip::default_action_params(p.arm);
  return aeromanip::ModelBasedOuterLoop<float, 3>(p);
}

}  // namespace

TEST_CASE("every fault is named, parses back and has its documented timing", "[faults]") {
  for (FaultKind k : all_faults()) {
    FaultKind back = FaultKind::kNone;
    REQUIRE(parse_fault(fault_name(k), &back));
    CHECK(back == k);
    CHECK(!fault_description(k, FaultParams()).empty());
  }
  FaultKind unused;
  CHECK_FALSE(parse_fault("gusts", &unused));
  CHECK(injector(FaultKind::kDropout).duration_ticks() == 30);       // 100 ms
  CHECK(injector(FaultKind::kNanBurst).duration_ticks() == 15);      // 50 ms
  CHECK(injector(FaultKind::kStuckAction).duration_ticks() == 150);  // 0.5 s = 50 policy ticks
  CHECK(injector(FaultKind::kGust).duration_ticks() == 300);         // 1 s
  CHECK(injector(FaultKind::kLatency).latency_ticks() == 6);         // 20 ms
  for (FaultKind k : {FaultKind::kLatency, FaultKind::kRotor, FaultKind::kPayload,
                      FaultKind::kEncoderNoise, FaultKind::kNone}) {
    CHECK(injector(k).end_tick() == kInject);
    CHECK(injector(k).active(5000) == (k != FaultKind::kNone));
    CHECK_FALSE(injector(k).active(kInject - 1));
  }
}

TEST_CASE("none and the plant-side faults leave the measurement untouched", "[faults]") {
  for (FaultKind k : {FaultKind::kNone, FaultKind::kRotor, FaultKind::kPayload, FaultKind::kGust,
                      FaultKind::kStuckAction}) {
    FaultInjector f = injector(k);
    for (long t = 0; t < 2000; ++t) REQUIRE(same(f.measurement(t, synthetic(t)), synthetic(t)));
  }
}

TEST_CASE("dropout freezes pose and velocity for exactly 100 ms of ticks", "[faults]") {
  FaultInjector f = injector(FaultKind::kDropout);
  long frozen = 0;
  for (long t = 0; t < 1500; ++t) {
    const Measurement in = synthetic(t);
    const Measurement out = f.measurement(t, in);
    const bool window = t >= kInject && t < kInject + 30;
    if (window) {
      ++frozen;
      const Measurement last = synthetic(kInject - 1);
      REQUIRE(out.p_WB == last.p_WB);
      REQUIRE(out.q_WB.coeffs() == last.q_WB.coeffs());
      REQUIRE(out.v_WB == last.v_WB);
      REQUIRE(out.p_WB != in.p_WB);  // really stale
      // gyro and encoders stay live
      REQUIRE(out.omega_B == in.omega_B);
      REQUIRE(out.theta_rad == in.theta_rad);
      REQUIRE(out.theta_dot_rad_s == in.theta_dot_rad_s);
    } else {
      REQUIRE(same(out, in));
    }
  }
  CHECK(frozen == 30);
}

TEST_CASE("NaN burst: every field NaN for exactly 50 ms of ticks, untouched otherwise",
          "[faults]") {
  FaultInjector f = injector(FaultKind::kNanBurst);
  long bad = 0;
  for (long t = 0; t < 1500; ++t) {
    const Measurement out = f.measurement(t, synthetic(t));
    if (t >= kInject && t < kInject + 15) {
      REQUIRE(all_nan(out));
      REQUIRE_FALSE(out.usable());
      ++bad;
    } else {
      REQUIRE(same(out, synthetic(t)));
      REQUIRE(out.usable());
    }
  }
  CHECK(bad == 15);
}

TEST_CASE("latency: from the injection on, the measurement of 6 ticks (20 ms) earlier",
          "[faults]") {
  FaultInjector f = injector(FaultKind::kLatency);
  for (long t = 0; t < 2400; ++t) {
    const Measurement out = f.measurement(t, synthetic(t));
    REQUIRE(same(out, synthetic(t >= kInject ? t - 6 : t)));
  }
}

TEST_CASE("encoder noise: joint angle and rate errors 5x their nominal std", "[faults]") {
  const aeromanip::sim::SensorParams<float> sp;
  FaultInjector f = injector(FaultKind::kEncoderNoise, 42);
  // Nominal: angle = quantisation only (q / sqrt(12)), rate = the configured Gaussian noise.
  const double q = double(sp.joint_angle_quantum_rad);
  CHECK(f.nominal_angle_std() ==
        Approx(std::sqrt(q * q / 12.0 +
                         double(sp.joint_angle_noise_rad) * double(sp.joint_angle_noise_rad))));
  CHECK(f.nominal_rate_std() == Approx(double(sp.joint_rate_noise_rad_s)));
  // total std = sqrt(nominal^2 + added^2) = 5 nominal
  CHECK(std::hypot(f.nominal_angle_std(), f.added_angle_std()) ==
        Approx(5 * f.nominal_angle_std()));
  CHECK(std::hypot(f.nominal_rate_std(), f.added_rate_std()) == Approx(5 * f.nominal_rate_std()));
  double sa = 0, sr = 0, ma = 0;
  long n = 0;
  for (long t = 0; t < kInject + 20000; ++t) {
    const Measurement in = synthetic(t);
    const Measurement out = f.measurement(t, in);
    REQUIRE(out.p_WB == in.p_WB);
    REQUIRE(out.omega_B == in.omega_B);
    if (t < kInject) {
      REQUIRE(same(out, in));
      continue;
    }
    for (int i = 0; i < 3; ++i) {
      const double da = double(out.theta_rad(i)) - double(in.theta_rad(i));
      const double dr = double(out.theta_dot_rad_s(i)) - double(in.theta_dot_rad_s(i));
      sa += da * da;
      sr += dr * dr;
      ma += da;
      ++n;
    }
  }
  // 60000 samples: the std estimate is within ~0.3 % (1 / sqrt(2n)); 3 % is ten times that.
  CHECK(std::sqrt(sa / double(n)) == Approx(f.added_angle_std()).epsilon(0.03));
  CHECK(std::sqrt(sr / double(n)) == Approx(f.added_rate_std()).epsilon(0.03));
  CHECK(std::abs(ma / double(n)) < 4 * f.added_angle_std() / std::sqrt(double(n)));
}

TEST_CASE("rotor: one commanded thrust scaled by 0.8 from the injection on", "[faults]") {
  const FaultInjector f = injector(FaultKind::kRotor);
  const Vector4 cmd(5, 6, 7, 8);
  CHECK(f.rotor_thrust(kInject - 1, cmd) == cmd);
  for (long t : {kInject, kInject + 1, 2399L}) {
    const Vector4 out = f.rotor_thrust(t, cmd);
    CHECK(out(0) == Approx(4.0f));
    CHECK(out.tail<3>() == cmd.tail<3>());
  }
  CHECK(injector(FaultKind::kNone).rotor_thrust(kInject, cmd) == cmd);
}

TEST_CASE("payload: 1.0 kg grasped at the injection tick, replacing the episode's payload",
          "[faults]") {
  Plant plant(reach_params().plant);
  plant.reset(7);
  REQUIRE(plant.holding_payload());
  const double drawn = double(plant.sample().payload_mass_kg);
  REQUIRE(drawn <= 0.5);
  const double m0 = double(plant.model().total_mass_kg());
  FaultInjector f = injector(FaultKind::kPayload);
  for (long t = 0; t < kInject; ++t) f.before_step(t, plant);
  CHECK(double(plant.model().total_mass_kg()) == Approx(m0).epsilon(1e-6));
  f.before_step(kInject, plant);
  CHECK(plant.holding_payload());
  CHECK(double(plant.model().payload.mass_kg) == Approx(1.0));
  CHECK(double(plant.model().total_mass_kg()) == Approx(m0 - drawn + 1.0).epsilon(1e-6));
}

TEST_CASE("gust: 5 N along +x of {W} for exactly 1 s, then the mean wind again", "[faults]") {
  Plant plant(reach_params().plant);
  plant.reset(3);
  FaultInjector f = injector(FaultKind::kGust);
  const Vector4 hover = Vector4::Constant(Scalar(7));
  long on = 0;
  for (long t = 0; t < 1500; ++t) {
    f.before_step(t, plant);
    plant.step(hover, JointVector::Zero());
    const bool window = t >= kInject && t < kInject + 300;
    const aeromanip::Vector3<float> expect =
        window ? aeromanip::Vector3<float>(5, 0, 0) : aeromanip::Vector3<float>::Zero();
    REQUIRE(plant.wind_force_W() == expect);
    on += window ? 1 : 0;
  }
  CHECK(on == 300);
}

namespace {
/// A policy whose action counts its calls (every output differs from the previous one).
struct CountingPolicy {
  struct Output {
    CampaignPolicy::ActionVector action;
    bool valid;
  };
  int calls = 0;
  Output update(const CampaignPolicy::ObservationVector&) noexcept {
    ++calls;
    return {CampaignPolicy::ActionVector::Constant(float(calls) * 1e-3f), true};
  }
  void reset() noexcept { calls = 0; }
};
}  // namespace

TEST_CASE("stuck action: the last valid output is returned while held, nothing evaluated",
          "[faults]") {
  CountingPolicy inner;
  CampaignPolicy p(inner);
  const CampaignPolicy::ObservationVector o = CampaignPolicy::ObservationVector::Zero();
  const FaultInjector f = injector(FaultKind::kStuckAction);
  long held = 0;
  float before = 0;
  for (long t = 0; t < 1500; t += 3) {  // the policy ticks
    p.set_hold(f.hold_action(t));
    const float a = p.update(o).action(0);
    if (t == kInject - 3) before = a;
    if (f.hold_action(t)) {
      REQUIRE(a == before);
      ++held;
    }
  }
  CHECK(held == 50);
  CHECK(p.held_updates() == 50);
  CHECK(inner.calls == 500 - 50);
  p.reset();
  CHECK(p.held_updates() == 0);
}

TEST_CASE("the command check finds non-finite and out-of-limit commands", "[faults]") {
  const ActuatorLimits l = ActuatorLimits::of(reach_params().plant.platform);
  CHECK(l.thrust_min_N == Approx(0.5));
  CHECK(l.thrust_max_N == Approx(16.0));
  const Vector4 ok(0.5f, 8, 16, 3);
  const JointVector tau(-3, 0, 3);
  CHECK(check_command(ok, tau, l).empty());
  Vector4 t = ok;
  t(2) = std::numeric_limits<float>::quiet_NaN();
  CHECK_FALSE(check_command(t, tau, l).empty());
  t = ok;
  t(1) = 16.01f;
  CHECK(check_command(t, tau, l).find("rotor 1") != std::string::npos);
  t = ok;
  t(3) = 0.49f;
  CHECK_FALSE(check_command(t, tau, l).empty());
  JointVector j = tau;
  j(1) = -3.01f;
  CHECK(check_command(ok, j, l).find("joint 1") != std::string::npos);
  j(1) = std::numeric_limits<float>::infinity();
  CHECK_FALSE(check_command(ok, j, l).empty());
}

TEST_CASE("recovery: first tick from which the error stays within the band for the hold",
          "[faults]") {
  std::vector<double> e(100, 0.01);
  for (int k = 20; k < 40; ++k) e[std::size_t(k)] = 0.2;  // the excursion
  e[50] = 0.2;                                            // one more spike
  CHECK(recovery_ticks(e, 10, 0.05, 5) == 0);             // within from tick 10 to 14 already
  CHECK(recovery_ticks(e, 20, 0.05, 5) == 20);            // back at 40, tick 40..44 within
  CHECK(recovery_ticks(e, 20, 0.05, 15) == 31);           // 40..54 contains the spike: from 51
  CHECK(recovery_ticks(e, 20, 0.05, 60) == -1);           // the window does not fit after the spike
  e[60] = std::numeric_limits<double>::quiet_NaN();
  CHECK(recovery_ticks(e, 51, 0.05, 10) == 10);  // 51..60 holds the NaN: from 61
  CHECK(recovery_ticks(e, 55, 0.05, 10) == 6);   // NaN counts as outside
}

// ---- closed-loop flights with the model-based outer loop ------------------------------------

TEST_CASE("closed loop: NaN burst is flagged, commands stay finite and inside the limits",
          "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  const FlightConfig cfg = gentle();
  std::vector<long> nonfinite, flagged;
  bool all_finite = true;
  const FlightResult r = fly<Tde>(
      cfg, FaultKind::kNanBurst, policy, 11, [&](const TickView& v, const auto& fc, const auto&) {
        if (!v.measurement.usable()) nonfinite.push_back(v.tick);
        if (fc.output().status.has(FlightFlag::kBadMeasurement)) flagged.push_back(v.tick);
        CHECK_FALSE(fc.output().status.has(FlightFlag::kFailsafe));
        all_finite = all_finite && fc.output().rotor_thrust_N.allFinite() &&
                     fc.output().joint_torque_Nm.allFinite() && v.thrust_sent_N.allFinite();
      });
  CHECK(r.survived);
  CHECK(all_finite);
  CHECK(r.violations == 0);
  REQUIRE(nonfinite.size() == 15);
  CHECK(nonfinite.front() == kInject);
  CHECK(nonfinite.back() == kInject + 14);
  CHECK(flagged == nonfinite);
  CHECK(r.bad_measurement_ticks == 15);
  CHECK(r.failsafe_ticks == 0);
}

TEST_CASE("closed loop: each fault perturbs the flight where and when it claims",
          "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  const FlightConfig cfg = gentle();
  const std::uint64_t seed = 5;

  SECTION("dropout: received pose constant for 30 ticks, the true one moves") {
    std::vector<Measurement> got, truth;
    fly<Tde>(cfg, FaultKind::kDropout, policy, seed,
             [&](const TickView& v, const auto&, const auto&) {
               got.push_back(v.measurement);
               truth.push_back(v.true_measurement);
             });
    for (long k = kInject; k < kInject + 30; ++k) {
      REQUIRE(got[std::size_t(k)].p_WB == truth[std::size_t(kInject - 1)].p_WB);
      REQUIRE(got[std::size_t(k)].q_WB.coeffs() == truth[std::size_t(kInject - 1)].q_WB.coeffs());
    }
    CHECK(truth[kInject + 29].p_WB != truth[kInject - 1].p_WB);
    CHECK(same(got[kInject + 30], truth[kInject + 30]));
    CHECK(same(got[kInject - 1], truth[kInject - 1]));
  }
  SECTION("latency: 6 ticks late from the injection") {
    std::vector<Measurement> got, truth;
    fly<Tde>(cfg, FaultKind::kLatency, policy, seed,
             [&](const TickView& v, const auto&, const auto&) {
               got.push_back(v.measurement);
               truth.push_back(v.true_measurement);
             });
    REQUIRE(got.size() == 2400);
    for (std::size_t k = 0; k < got.size(); ++k)
      REQUIRE(same(got[k], truth[long(k) >= kInject ? k - 6 : k]));
  }
  SECTION("rotor: rotor 0 gets 80 % of its command from the injection") {
    long scaled = 0;
    fly<Tde>(cfg, FaultKind::kRotor, policy, seed,
             [&](const TickView& v, const auto& fc, const auto&) {
               const Vector4& cmd = fc.output().rotor_thrust_N;
               const float expect0 = v.tick >= kInject ? 0.8f * cmd(0) : cmd(0);
               REQUIRE(v.thrust_sent_N(0) == expect0);
               REQUIRE(v.thrust_sent_N.tail<3>() == cmd.tail<3>());
               scaled += v.tick >= kInject ? 1 : 0;
             });
    CHECK(scaled == 2400 - kInject);
  }
  SECTION("payload: the total mass rises by 1.0 kg minus the drawn payload at the injection") {
    std::vector<double> mass;
    double drawn = 0;
    fly<Tde>(cfg, FaultKind::kPayload, policy, seed,
             [&](const TickView&, const auto&, const auto& env) {
               mass.push_back(double(env.plant().model().total_mass_kg()));
               drawn = double(env.plant().sample().payload_mass_kg);
             });
    CHECK(mass[kInject - 1] == Approx(mass[0]));
    CHECK(mass[kInject] - mass[kInject - 1] == Approx(1.0 - drawn).epsilon(1e-4));
    CHECK(mass.back() == Approx(mass[kInject]));
  }
  SECTION("gust: 5 N along +x for 300 ticks") {
    long on = 0;
    fly<Tde>(cfg, FaultKind::kGust, policy, seed,
             [&](const TickView& v, const auto&, const auto& env) {
               const bool window = v.tick >= kInject && v.tick < kInject + 300;
               REQUIRE(env.plant().wind_force_W().x() == (window ? 5.0f : 0.0f));
               on += window ? 1 : 0;
             });
    CHECK(on == 300);
  }
  SECTION("encoder noise: 5x the nominal joint-rate error after the injection") {
    double before = 0, after = 0;
    long nb = 0, na = 0;
    fly<Tde>(cfg, FaultKind::kEncoderNoise, policy, seed,
             [&](const TickView& v, const auto&, const auto&) {
               const JointVector d =
                   v.measurement.theta_dot_rad_s - v.true_measurement.theta_dot_rad_s;
               (v.tick < kInject ? before : after) += double(d.squaredNorm());
               (v.tick < kInject ? nb : na) += 3;
               REQUIRE(v.measurement.p_WB == v.true_measurement.p_WB);
             });
    CHECK(before == 0.0);
    const double expect = std::sqrt(24.0) * 0.01;  // added std: sqrt(5^2 - 1) x 0.01 rad/s
    CHECK(std::sqrt(after / double(na)) == Approx(expect).epsilon(0.05));  // 4500 samples: ~1 %
  }
  SECTION("stuck action: the raw action is constant for 50 policy ticks") {
    std::vector<CampaignPolicy::ActionVector> raw;  // per policy tick
    fly<Tde>(cfg, FaultKind::kStuckAction, policy, seed,
             [&](const TickView& v, const auto& fc, const auto&) {
               if (v.tick % 3 == 0) raw.push_back(fc.telemetry().raw_action);
             });
    const std::size_t i0 = kInject / 3;
    for (std::size_t i = i0; i < i0 + 50; ++i) REQUIRE(raw[i] == raw[i0 - 1]);
    CHECK(raw[i0 + 50] != raw[i0 - 1]);
    CHECK(raw[i0 - 1] != raw[i0 - 2]);  // the policy's output moves when not held
    CHECK(policy.held_updates() == 50);
  }
}

TEST_CASE("closed loop: every fault with two inner loops, survived without a command violation",
          "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  const FlightConfig cfg = gentle();
  for (FaultKind k : all_faults()) {
    INFO(fault_name(k));
    const FlightResult a = fly<Tde>(cfg, k, policy, 21);
    CHECK(a.survived);
    CHECK(a.violations == 0);
    CHECK(a.first_violation.empty());
    const FlightResult b = fly<aeromanip::CascadedPidController<float, 3>>(cfg, k, policy, 21);
    CHECK(b.survived);
    CHECK(b.violations == 0);
  }
}

TEST_CASE(
    "closed loop: one seed is one flight, bit-identical on repeat and the same for every fault "
    "until the injection",
    "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  const FlightConfig cfg = gentle();
  const FlightResult a = fly<Tde>(cfg, FaultKind::kGust, policy, 99);
  const FlightResult b = fly<Tde>(cfg, FaultKind::kGust, policy, 99);
  CHECK(a.rmse_m == b.rmse_m);
  CHECK(a.band_m == b.band_m);
  CHECK(a.recovery_s == b.recovery_s);
  // Before the injection every fault flies the same flight: the same pre-fault band.
  for (FaultKind k : all_faults()) CHECK(fly<Tde>(cfg, k, policy, 99).band_m == a.band_m);
  CHECK(fly<Tde>(cfg, FaultKind::kGust, policy, 100).band_m != a.band_m);
}

TEST_CASE("closed loop: the model-based reference holds the goal and a gust costs recovery time",
          "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  FlightConfig cfg = gentle();
  cfg.faults.gust_force_W_N = Eigen::Vector3d(15, 0, 0);  // strong enough to leave the band
  const FlightResult none = fly<Tde>(cfg, FaultKind::kNone, policy, 8);
  const FlightResult gust = fly<Tde>(cfg, FaultKind::kGust, policy, 8);
  REQUIRE(none.survived);
  REQUIRE(gust.survived);
  CHECK(none.recovery_s == 0.0);
  CHECK(gust.rmse_m > none.rmse_m);
  CHECK(gust.recovery_s > 0.0);
  CHECK(std::isfinite(gust.recovery_s));
}

TEST_CASE("closed loop: a command outside the asserted limits is counted and reported",
          "[faults][flight]") {
  auto outer = model_based_outer_loop();
  CampaignPolicy policy(outer);
  FlightConfig cfg = gentle();
  ActuatorLimits tight = ActuatorLimits::of(cfg.task.plant.platform);
  tight.thrust_max_N = 6.0;  // below the hover share of a rotor (about 8 N)
  cfg.limits = tight;
  const FlightResult r = fly<Tde>(cfg, FaultKind::kNone, policy, 8);
  CHECK(r.violations > 1000);
  CHECK(r.first_violation.find("tick 0 ") == 0);
  CHECK(r.first_violation.find("outside [0.5, 6] N") != std::string::npos);
}
