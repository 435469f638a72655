// sim::Plant: physics laws as independent references (momentum balance, angular momentum about
// the CoM in free fall, energy drift vs step size), actuators and motor lag against closed forms,
// domain randomisation ranges and replay, grasp/release, bad input, allocation-free stepping.
#include <catch2/catch.hpp>
#include <cstdio>

#include "aeromanip/sim/plant.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using namespace aeromanip::sim;
using aeromanip_test::AllocationGuard;

namespace {
template <typename S>
PlantParams<S, 3> conservative_params(Integrator integ, int substeps) {
  PlantParams<S, 3> pp;
  pp.integrator = integ;
  pp.physics_substeps = substeps;
  pp.platform.rotor.thrust_min_N = S(0);
  for (auto& a : pp.platform.joint_actuators) a.damping_Nms_per_rad = S(0);
  pp.joint_stop_stiffness_Nm_per_rad = S(0);
  pp.joint_stop_damping_Nms_per_rad = S(0);
  pp.randomization.enabled = false;
  return pp;
}
template <typename S>
PlantState<S, 3> moving_state() {
  PlantState<S, 3> x;
  x.p_WB = Vector3<S>(S(0.1), S(-0.2), S(2));
  x.q_WB = Quaternion<S>(Eigen::AngleAxis<S>(S(0.4), Vector3<S>(S(1), S(2), S(0.5)).normalized()));
  x.q = Vector3<S>(S(0.3), S(-0.6), S(0.4));
  x.v_WB = Vector3<S>(S(0.5), S(0.2), S(-0.3));
  x.omega_B = Vector3<S>(S(0.8), S(-0.5), S(1.2));
  x.q_dot = Vector3<S>(S(1.5), S(-2.0), S(3.0));
  return x;
}
// Generalised momentum M v: rows 0-2 = linear momentum in {W}, rows 3-5 = angular momentum about
// the {B} origin in {B}.
template <typename S>
void momenta(Plant<S, 3>& plant, Vector3<S>& P_W, Vector3<S>& L_com_W) {
  const auto M = plant.compute_mass_matrix();
  const auto v = Plant<S, 3>::velocity_vector(plant.state());
  const Eigen::Matrix<S, 9, 1> p = M * v;
  const Matrix3<S> R = plant.state().q_WB.toRotationMatrix();
  MultibodyData<S, 3> d;
  compute_kinematics(plant.model(), d, plant.state().q_WB, plant.state().q);
  P_W = p.template head<3>();
  L_com_W = R * Vector3<S>(p.template segment<3>(3)) - (R * com_B(d)).cross(P_W);
}
}  // namespace

TEST_CASE("Linear momentum rate equals the external force (thrust, gravity, wind)",
          "[sim][plant]") {
  auto pp = conservative_params<double>(Integrator::kRk4, 1);
  pp.control_dt_s = 1e-4;
  pp.wind.mean_force_W = Eigen::Vector3d(1.5, -0.7, 0.3);
  Plant<double, 3> plant(pp);
  plant.reset_nominal(moving_state<double>(), 0.25);
  const Eigen::Vector4d thrust(6, 7, 8, 9);
  // Settle the motor lag at this thrust so the force is constant during the check.
  plant.step(thrust, Eigen::Vector3d(0.2, -0.1, 0.05));
  Eigen::Vector3d P0, L0, P1, L1;
  momenta(plant, P0, L0);
  const Eigen::Vector4d T0 = plant.rotor_thrust_N();
  const Eigen::Matrix3d R0 = plant.state().q_WB.toRotationMatrix();
  plant.step(thrust, Eigen::Vector3d(0.2, -0.1, 0.05));
  momenta(plant, P1, L1);
  const Eigen::Matrix3d R1 = plant.state().q_WB.toRotationMatrix();
  const Eigen::Vector4d T1 = plant.rotor_thrust_N();
  const double m = plant.model().base.mass_kg + plant.model().arm.total_mass_kg() + 0.25;
  // RK4 holds the rotor force in {W} over a physics step at the thrust after the motor update.
  (void)T0;
  (void)R1;
  const Eigen::Vector3d F =
      R0 * Eigen::Vector3d(0, 0, T1.sum()) + m * plant.model().gravity_W + pp.wind.mean_force_W;
  const Eigen::Vector3d dP = (P1 - P0) / pp.control_dt_s;
  INFO("dP/dt " << dP.transpose() << "\nF " << F.transpose());
  // The force is constant over the step and joint torques are internal, so P advances by h F
  // up to RK4 truncation (O(h^5)) and round-off of P / h (~1e-16 * |P| / 1e-4 ~ 1e-11 N).
  CHECK((dP - F).norm() < 1e-6 * F.norm());
}

TEST_CASE("Free fall with internal joint torques conserves angular momentum about the CoM",
          "[sim][plant]") {
  auto pp = conservative_params<double>(Integrator::kRk4Lie, 4);
  Plant<double, 3> plant(pp);
  plant.reset_nominal(moving_state<double>(), 0.3);
  plant.set_rotor_thrust(Eigen::Vector4d::Zero());
  Eigen::Vector3d P0, L0, P, L;
  momenta(plant, P0, L0);
  for (int k = 0; k < 300; ++k) {
    const double t = k / 300.0;
    REQUIRE(plant.step(Eigen::Vector4d::Zero(),
                       Eigen::Vector3d(0.3 * std::sin(5 * t), -0.2 * std::cos(3 * t), 0.05)) ==
            StepStatus::kOk);
  }
  momenta(plant, P, L);
  INFO("L0 " << L0.transpose() << "\nL1 " << L.transpose());
  // Uniform gravity has no moment about the CoM, joint torques are internal: L is an invariant.
  // RK4 at h = 1/1200 s over 1 s of fast arm motion: truncation ~1e-9 relative, bound 1e-6.
  CHECK((L - L0).norm() < 1e-6 * L0.norm());
  // Linear momentum changes by m g t (gravity only); the integrator advances v, not P, so P
  // carries RK4 truncation of the configuration-dependent map v -> P (measured 3.3e-7 N s).
  const double m = plant.model().base.mass_kg + plant.model().arm.total_mass_kg() + 0.3;
  CHECK((P - P0 - m * plant.model().gravity_W * 1.0).norm() < 1e-6 * m * 9.8);
}

TEST_CASE("Energy drift with actuation and damping off shrinks with the step size",
          "[sim][plant][integrator]") {
  std::printf(
      "[energy] max |E(t) - E(0)| over 2 s (sampled at 60 Hz) / max kinetic energy; free fall, arm "
      "swinging, springs on, damping/actuation/stops off:\n");
  for (const Integrator integ :
       {Integrator::kSemiImplicitEuler, Integrator::kRk4, Integrator::kRk4Lie}) {
    const char* name =
        integ == Integrator::kRk4 ? "RK4" : (integ == Integrator::kRk4Lie ? "RK4-Lie" : "Euler");
    double prev = 0;
    for (const int sub : {1, 2, 4, 8}) {
      Plant<double, 3> plant(conservative_params<double>(integ, sub));
      plant.reset_nominal(moving_state<double>(), 0.2);
      plant.set_rotor_thrust(Eigen::Vector4d::Zero());
      const double e0 = plant.compute_energy();
      double worst = 0, ekin_max = 0;
      for (int k = 0; k < 600; ++k) {
        plant.step(Eigen::Vector4d::Zero(), Eigen::Vector3d::Zero());
        if (k % 5 != 4) continue;  // sampled every 5 control steps (keeps Debug builds fast)
        const auto v = Plant<double, 3>::velocity_vector(plant.state());
        ekin_max = std::max(ekin_max, 0.5 * v.dot(plant.compute_mass_matrix() * v));
        worst = std::max(worst, std::abs(plant.compute_energy() - e0));
      }
      const double rel = worst / ekin_max;
      std::printf("[energy] %-7s dt = 1/%-5d s: %.3e (%.3e J)\n", name, 300 * sub, rel, worst);
      if (sub > 1) {
        // Order p: halving dt divides the drift by ~2^p. Euler p = 1 (bound 1.6x), MuJoCo's RK4
        // p = 2 on the attitude (bound 3x), RK4-Lie p = 4 (bound 10x) until round-off.
        const double factor = integ == Integrator::kSemiImplicitEuler
                                  ? 1.6
                                  : (integ == Integrator::kRk4 ? 3.0 : 10.0);
        if (rel > 1e-13) CHECK(rel < prev / factor);
      }
      prev = rel;
    }
    if (integ == Integrator::kRk4Lie) CHECK(prev < 1e-10);
  }
}

TEMPLATE_TEST_CASE("Motor lag and joint actuator limits follow their closed forms", "[sim][plant]",
                   float, double) {
  using S = TestType;
  PlantParams<S, 3> pp;
  pp.randomization.enabled = false;
  Plant<S, 3> plant(pp);
  plant.reset_nominal(PlantState<S, 3>());
  const S T0 = plant.rotor_thrust_N()(0);
  const S target = S(12);
  plant.step(Eigen::Matrix<S, 4, 1>::Constant(target), Vector3<S>::Zero());
  using std::exp;
  const S expect = target + (T0 - target) * exp(-pp.control_dt_s / pp.platform.rotor.tau_up_s);
  // Exact ZOH solution composed over 4 sub-steps: round-off only.
  CHECK(plant.rotor_thrust_N()(0) ==
        Approx(expect).epsilon(S(100) * std::numeric_limits<S>::epsilon()));
  // Thrust command beyond kT w_max^2 saturates there (16.07 N) and at thrust_max (16 N).
  CHECK(plant.motor_params().thrust_max_N <= pp.platform.rotor.thrust_max_N);
  const auto& a = pp.platform.joint_actuators[0];
  CHECK(joint_actuator_torque(a, S(5), S(0)) == a.torque_limit_Nm);
  CHECK(joint_actuator_torque(a, S(-5), S(0)) == -a.torque_limit_Nm);
  // Droop: at 6 rad/s, stall * (1 - 6 / 8.06) = 0.7667 Nm available in the direction of motion.
  CHECK(joint_actuator_torque(a, S(1.5), S(6)) ==
        Approx(a.stall_torque_Nm * (S(1) - S(6) / a.no_load_speed_rad_s)));
  // Braking (command against the motion) keeps the full limit.
  CHECK(joint_actuator_torque(a, S(-5), S(6)) == -a.torque_limit_Nm);
  CHECK(joint_actuator_torque(a, S(1), S(9)) == S(0));  // beyond no-load speed
  CHECK(joint_actuator_torque(a, std::numeric_limits<S>::quiet_NaN(), S(0)) == S(0));
  CHECK(joint_limit_torque(S(1.6), S(1), S(-1.57), S(1.57), S(20), S(0.2)) ==
        Approx(-S(20) * S(0.03) - S(0.2)));
  CHECK(joint_limit_torque(S(0), S(1), S(-1.57), S(1.57), S(20), S(0.2)) == S(0));
}

TEST_CASE("Domain randomisation draws the paper's ranges and replays by seed", "[sim][plant][dr]") {
  PlantParams<double, 3> pp;
  Plant<double, 3> plant(pp);
  const auto& nominal = pp.platform;
  double lo_m = 1, hi_m = 0, lo_s = 2, hi_s = 0, lo_t = 2, hi_t = 0, lo_k = 2, hi_k = 0, lo_d = 2,
         hi_d = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    plant.reset(seed);
    const auto& s = plant.sample();
    REQUIRE(plant.holding_payload());
    const double m = plant.model().payload.mass_kg;
    const double scale =
        plant.model().arm.T_last_E.translation().norm() / nominal.arm.T_last_E.translation().norm();
    const double tau = plant.motor_params().tau_up_s / nominal.rotor.tau_up_s;
    CHECK(plant.motor_params().tau_down_s / nominal.rotor.tau_down_s == Approx(tau));
    CHECK(scale == Approx(s.link_length_scale));
    // Consistent inertial scaling: inertia about the CoM x s^2, masses kept.
    CHECK(plant.model().arm.joints[1].link.inertia_com_kgm2(1, 1) ==
          Approx(nominal.arm.joints[1].link.inertia_com_kgm2(1, 1) * scale * scale));
    CHECK(plant.model().arm.joints[1].link.mass_kg == nominal.arm.joints[1].link.mass_kg);
    lo_m = std::min(lo_m, m), hi_m = std::max(hi_m, m);
    lo_s = std::min(lo_s, scale), hi_s = std::max(hi_s, scale);
    lo_t = std::min(lo_t, tau), hi_t = std::max(hi_t, tau);
    for (int i = 0; i < 3; ++i) {
      const double k = plant.joint_stiffness()(i) / nominal.joint_actuators[0].stiffness_Nm_per_rad;
      const double d = plant.joint_damping()(i) / nominal.joint_actuators[0].damping_Nms_per_rad;
      lo_k = std::min(lo_k, k), hi_k = std::max(hi_k, k);
      lo_d = std::min(lo_d, d), hi_d = std::max(hi_d, d);
    }
    CHECK(plant.model().arm.within_limits(plant.state().q));
  }
  // 400 uniform draws (1200 for the per-joint factors): extremes within 2 % of the range ends.
  CHECK(lo_m >= 0.1);
  CHECK(lo_m < 0.108);
  CHECK(hi_m <= 0.5);
  CHECK(hi_m > 0.492);
  CHECK(lo_s >= 0.8);
  CHECK(lo_s < 0.808);
  CHECK(hi_s <= 1.2);
  CHECK(hi_s > 1.192);
  CHECK(lo_t >= 0.95 - 1e-12);
  CHECK(lo_t < 0.952);
  CHECK(hi_t <= 1.05 + 1e-12);
  CHECK(hi_t > 1.048);
  CHECK(lo_k >= 0.5);
  CHECK(lo_k < 0.51);
  CHECK(hi_k <= 1.5);
  CHECK(hi_k > 1.49);
  CHECK(lo_d >= 0.9);
  CHECK(lo_d < 0.902);
  CHECK(hi_d <= 1.1);
  CHECK(hi_d > 1.098);

  // Same seed: bit-identical replay (including the wind gust process).
  pp.wind.gust_std_N = 0.5;
  Plant<double, 3> a(pp), b(pp);
  a.reset(77);
  b.reset(5);
  b.reset(77);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector4d T = Eigen::Vector4d::Constant(7.5 + 0.01 * k);
    const Eigen::Vector3d tau(0.1, -0.1, 0.02);
    a.step(T, tau);
    b.step(T, tau);
  }
  CHECK(a.state().p_WB == b.state().p_WB);
  CHECK(a.state().q_dot == b.state().q_dot);
  CHECK(a.wind_force_W() == b.wind_force_W());
  CHECK(a.wind_force_W() != pp.wind.mean_force_W);
}

TEST_CASE("Grasp and release change mass, CoM and inertia abruptly, velocity kept",
          "[sim][plant][payload]") {
  PlantParams<double, 3> pp;
  pp.randomization.enabled = false;
  Plant<double, 3> plant(pp);
  plant.reset_nominal(moving_state<double>());
  const auto M_empty = plant.compute_mass_matrix();
  const auto v = plant.state().v_WB;
  REQUIRE(plant.grasp(0.4));
  const auto M_full = plant.compute_mass_matrix();
  CHECK(M_full(0, 0) - M_empty(0, 0) == Approx(0.4));
  CHECK(plant.end_effector_pose().translation().allFinite());
  // A point mass at {E}: the wrist-roll inertia grows by the sphere's own 2/5 m r^2 only (E is
  // on the roll axis), the shoulder's by much more (0.36 m lever).
  CHECK(M_full(8, 8) - M_empty(8, 8) == Approx(0.4 * 0.4 * 0.03 * 0.03).epsilon(1e-9));
  CHECK(M_full(6, 6) - M_empty(6, 6) > 0.4 * 0.3 * 0.3);
  CHECK(plant.state().v_WB == v);
  plant.release();
  CHECK((plant.compute_mass_matrix() - M_empty).cwiseAbs().maxCoeff() < 1e-15);
  // Invalid payloads are refused and leave the model unchanged.
  CHECK_FALSE(plant.grasp(-1.0));
  CHECK_FALSE(plant.grasp(std::nan("")));
  LinkInertia<double> bad;
  bad.mass_kg = 0.2;
  bad.inertia_com_kgm2 = Eigen::Vector3d(1e-4, 1e-4, 5e-4).asDiagonal();  // violates triangle ineq.
  CHECK_FALSE(plant.grasp(bad));
  CHECK_FALSE(plant.holding_payload());
}

TEMPLATE_TEST_CASE("Bad input: non-finite commands and states are rejected with a status",
                   "[sim][plant][bad-input]", float, double) {
  using S = TestType;
  using V4 = Eigen::Matrix<S, 4, 1>;
  PlantParams<S, 3> pp;
  Plant<S, 3> a(pp), b(pp);
  a.reset(3);
  b.reset(3);
  const V4 T = V4::Constant(S(8));
  const Vector3<S> tau(S(0.1), S(0), S(0));
  a.step(T, tau);
  b.step(T, tau);
  const S nan = std::numeric_limits<S>::quiet_NaN();
  // NaN thrust and Inf torque: last good commands are used and the step reports it.
  CHECK(a.step(V4::Constant(nan), Vector3<S>(std::numeric_limits<S>::infinity(), S(0), S(0))) ==
        StepStatus::kInputRejected);
  CHECK(b.step(T, tau) == StepStatus::kOk);
  CHECK(a.state().p_WB == b.state().p_WB);
  CHECK(a.state().q_dot == b.state().q_dot);
  // Recovers when data are sane again.
  CHECK(a.step(T, tau) == StepStatus::kOk);
  PlantState<S, 3> bad = a.state();
  bad.omega_B(1) = nan;
  const auto before = a.state();
  CHECK_FALSE(a.set_state(bad));
  CHECK(a.state().omega_B == before.omega_B);
  // A finite but absurd state that overflows during the step: the step is undone.
  PlantState<S, 3> wild = a.state();
  wild.omega_B = Vector3<S>::Constant(std::numeric_limits<S>::max() / S(4));
  REQUIRE(a.set_state(wild));
  const S t_before = a.time_s();
  CHECK(a.step(T, tau) == StepStatus::kStateRejected);
  CHECK(a.state().finite());
  CHECK(a.state().omega_B == wild.omega_B);
  CHECK(a.time_s() == t_before);
  // Invalid configurations fail at validation with a clear message.
  PlantParams<S, 3> q = pp;
  q.platform.base.mass_kg = S(-1);
  REQUIRE(q.validate() != nullptr);
  CHECK(std::string(q.validate()).find("platform invalid") != std::string::npos);
  q = pp;
  q.platform.arm.joints[1].T_parent_joint = SE3<S>();
  REQUIRE(q.validate() != nullptr);
  CHECK(std::string(q.validate()) == "zero link length");
  q = pp;
  q.platform.arm.joints[2].link.inertia_com_kgm2(0, 0) = S(0);
  CHECK(q.validate() != nullptr);
  q = pp;
  q.physics_substeps = 0;
  CHECK(q.validate() != nullptr);
  q = pp;
  q.randomization.payload_mass_kg = Range<S>{S(0.5), S(0.1)};
  CHECK(q.validate() != nullptr);
  CHECK(pp.validate() == nullptr);
}

TEMPLATE_TEST_CASE("Plant reset and step do not allocate", "[sim][plant][alloc]", float, double) {
  using S = TestType;
  for (const Integrator integ :
       {Integrator::kSemiImplicitEuler, Integrator::kRk4, Integrator::kRk4Lie}) {
    PlantParams<S, 3> pp;
    pp.integrator = integ;
    pp.wind.gust_std_N = S(0.3);
    Plant<S, 3> plant(pp);
    AllocationGuard guard;
    plant.reset(9);
    for (int k = 0; k < 30; ++k)
      plant.step(Eigen::Matrix<S, 4, 1>::Constant(S(8)), Vector3<S>(S(0.1), S(0), S(0)));
    plant.grasp(S(0.2));
    plant.release();
    const auto pose = plant.end_effector_pose();
    if (aeromanip_test::allocation_counting_enabled()) REQUIRE(guard.count() == 0);
    CHECK(pose.translation().allFinite());
    CHECK(plant.state().finite());
  }
}
