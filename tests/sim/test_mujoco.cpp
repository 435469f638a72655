// Cross-checks against MuJoCo 2.2.2 (an independent engine) on the model written by
// sim::write_mjcf from the same parameters: mass matrix and bias forces at hundreds of random
// states of randomised models, trajectories under identical input sequences (seconds), and the
// grasp/release mass changes. Also pins MuJoCo's free-joint conventions that the plant relies on.
#include <catch2/catch.hpp>
#include <cstdio>

#include "mujoco_plant.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using namespace aeromanip::sim;
using aeromanip::mujoco_adapter::MujocoPlant;
using V9 = Eigen::Matrix<double, 9, 1>;

namespace {
PlantState<double, 3> random_state() {
  PlantState<double, 3> s;
  s.p_WB = aeromanip_test::uniform_vector<double, 3>(-2, 2);
  s.q_WB = aeromanip_test::random_quaternion<double>();
  s.q = aeromanip_test::uniform_vector<double, 3>(-1.5, 1.5);
  s.v_WB = aeromanip_test::uniform_vector<double, 3>(-2, 2);
  s.omega_B = aeromanip_test::uniform_vector<double, 3>(-3, 3);
  s.q_dot = aeromanip_test::uniform_vector<double, 3>(-4, 4);
  return s;
}
double state_distance(const PlantState<double, 3>& a, const PlantState<double, 3>& b) {
  double d = (a.p_WB - b.p_WB).cwiseAbs().maxCoeff();
  d = std::max(d, geodesic_angle(a.q_WB, b.q_WB));
  d = std::max(d, (a.q - b.q).cwiseAbs().maxCoeff());
  d = std::max(d, (a.v_WB - b.v_WB).cwiseAbs().maxCoeff());
  d = std::max(d, (a.omega_B - b.omega_B).cwiseAbs().maxCoeff());
  d = std::max(d, (a.q_dot - b.q_dot).cwiseAbs().maxCoeff());
  return d;
}
}  // namespace

TEST_CASE("MJCF model compiles with the same structure and mass", "[sim][mujoco]") {
  Plant<double, 3> plant{PlantParams<double, 3>()};
  plant.reset(42);
  MujocoPlant<3> mj(plant);
  INFO(mj.error() << "\n" << mj.xml());
  REQUIRE(mj.ok());
  CHECK(mj.model()->nv == 9);
  CHECK(mj.model()->nq == 10);
  CHECK(mj.model()->nbody == 6);
  CHECK(mj.model()->opt.integrator == mjINT_EULER);
  CHECK(mj.model()->opt.timestep == Approx(1.0 / 1200.0).epsilon(1e-15));
  const double m_ours = plant.model().base.mass_kg + plant.model().arm.total_mass_kg() +
                        plant.model().payload.mass_kg;
  CHECK(mj_getTotalmass(mj.model()) == Approx(m_ours).epsilon(1e-14));
}

TEST_CASE("MuJoCo free joint: qvel = (v in world, omega in body), qpos quat (w,x,y,z)",
          "[sim][mujoco][conventions]") {
  Plant<double, 3> plant{PlantParams<double, 3>()};
  plant.reset_nominal(PlantState<double, 3>());
  MujocoPlant<3> mj(plant);
  REQUIRE(mj.ok());
  mjModel* m = mj.model();
  mjData* d = mj.data();
  m->opt.gravity[2] = 0;
  PlantState<double, 3> s;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.v_WB = Eigen::Vector3d(0.3, -0.2, 0.1);
  s.omega_B = Eigen::Vector3d(0.5, -0.4, 0.2);
  mj.set_state(s);
  // The velocity of the base origin in world must be qvel[0:3] whatever the attitude.
  double vel6[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, 1, vel6, 0);  // (angular, linear) in world frame
  CHECK(vel6[3] == Approx(0.3).margin(1e-14));
  CHECK(vel6[4] == Approx(-0.2).margin(1e-14));
  const Eigen::Vector3d omega_W = s.q_WB * s.omega_B;
  for (int k = 0; k < 3; ++k) CHECK(vel6[k] == Approx(omega_W(k)).margin(1e-14));
  // Position integration: q <- q * exp(h omega_B) with (w, x, y, z) storage.
  mj_step(m, d);
  const Eigen::Quaterniond expect =
      s.q_WB * so3_exp_quat(Eigen::Vector3d(m->opt.timestep * mj.state().omega_B));
  CHECK(geodesic_angle(mj.state().q_WB, expect) < 1e-9);
}

TEST_CASE("Mass matrix and bias forces equal MuJoCo's at random states", "[sim][mujoco]") {
  aeromanip_test::rng(21);
  Plant<double, 3> plant{PlantParams<double, 3>()};
  plant.reset(1);
  MujocoPlant<3> mj(plant);
  REQUIRE(mj.ok());
  double worst_M = 0, worst_h = 0;
  int n = 0;
  for (int model_seed = 1; model_seed <= 10; ++model_seed) {
    plant.reset(static_cast<std::uint64_t>(model_seed));  // randomised lengths/payload/joints
    if (model_seed % 3 == 0) plant.release();
    mj.sync_model(plant);
    for (int trial = 0; trial < 30; ++trial, ++n) {
      const auto x = random_state();
      REQUIRE(plant.set_state(x));
      mj.set_state(x);
      const Eigen::Matrix<double, 9, 9> M = plant.compute_mass_matrix();
      const V9 h = plant.compute_bias();
      const Eigen::Matrix<double, 9, 9> Mm = mj.mass_matrix();
      const V9 hm = mj.bias();
      const double eM = (M - Mm).cwiseAbs().maxCoeff() / Mm.cwiseAbs().maxCoeff();
      const double eh = (h - hm).cwiseAbs().maxCoeff() / hm.cwiseAbs().maxCoeff();
      worst_M = std::max(worst_M, eM);
      worst_h = std::max(worst_h, eh);
      INFO("model " << model_seed << " trial " << trial << "\nours\n"
                    << M << "\nmujoco\n"
                    << Mm << "\nh ours " << h.transpose() << "\nh mujoco " << hm.transpose());
      // Same quantities through two different recursions in double: round-off only. 1e-11
      // relative to the largest entry leaves ~1e4 eps for MuJoCo's subtree-CoM reference and
      // the principal-axis inertia it stores (eigen-decomposed in the compiler/adapter).
      REQUIRE(eM < 1e-11);
      REQUIRE(eh < 1e-11);
    }
  }
  std::printf("[mujoco] M and h at %d states: max rel err M %.3g, h %.3g\n", n, worst_M, worst_h);
}

TEST_CASE(
    "Trajectories under identical inputs agree with MuJoCo over seconds, with grasp and "
    "release",
    "[sim][mujoco]") {
  for (const Integrator integ : {Integrator::kSemiImplicitEuler, Integrator::kRk4}) {
    PlantParams<double, 3> pp;
    pp.integrator = integ;
    pp.physics_substeps = integ == Integrator::kRk4 ? 1 : 4;
    Plant<double, 3> plant(pp);
    PlantState<double, 3> x0;
    x0.p_WB = Eigen::Vector3d(0, 0, 1.5);
    x0.q = Eigen::Vector3d(0.3, -0.5, 0.2);
    plant.reset_nominal(x0, 0.2);
    MujocoPlant<3> mj(plant);
    REQUIRE(mj.ok());
    const double hover = plant.rotor_thrust_N()(0);
    double worst = 0;
    bool grasped = true;
    const int steps = 3 * 300;  // 3 s at 300 Hz
    for (int k = 0; k < steps; ++k) {
      const double t = k / 300.0;
      // Smooth, rich input: differential thrust and joint torques inside the actuator limits.
      Eigen::Vector4d thrust;
      for (int i = 0; i < 4; ++i) thrust(i) = hover * (1.0 + 0.03 * std::sin(2.0 * t + i));
      const Eigen::Vector3d tau(0.15 * std::sin(3 * t), 0.1 * std::cos(2 * t),
                                0.02 * std::sin(5 * t));
      if (k == 300) {  // release at 1 s, grasp a 0.35 kg payload at 2 s
        plant.release();
        mj.release();
        grasped = false;
      }
      if (k == 600) {
        plant.grasp(0.35);
        mj.grasp(plant.model().payload);
        grasped = true;
      }
      REQUIRE(plant.step(thrust, tau) == StepStatus::kOk);
      mj.step(thrust, tau);
      worst = std::max(worst, state_distance(plant.state(), mj.state()));
    }
    CHECK(grasped);
    std::printf("[mujoco] %s trajectory 3 s (release 1 s, grasp 2 s): max state difference %.3g\n",
                integ == Integrator::kRk4 ? "RK4" : "Euler", worst);
    // Same discretisation in both engines (Euler with implicit damping; RK4 with the actuation
    // held in {W} over a step, as MuJoCo holds xfrc_applied): differences are round-off (~1e-16
    // per step) amplified by the open-loop, tumbling attitude dynamics over 900 steps; measured
    // ~1e-13, bound 1e-8 leaves margin for other compilers/flags.
    CHECK(worst < 1e-8);
    // The payload change itself is visible: mass differs by the payload in both engines.
    CHECK(mj_getTotalmass(mj.model()) ==
          Approx(plant.model().base.mass_kg + plant.model().arm.total_mass_kg() + 0.35)
              .epsilon(1e-14));
  }
}

TEST_CASE("Randomised models with wind: trajectories agree with MuJoCo (model sync at run time)",
          "[sim][mujoco][dr]") {
  // Stiffness, damping, scaled link offsets and the payload only enter through sync_model();
  // M/h at random states cannot see the passive joint terms, a trajectory does.
  PlantParams<double, 3> pp;
  Plant<double, 3> plant(pp);
  plant.reset(1);
  MujocoPlant<3> mj(plant);
  REQUIRE(mj.ok());
  double worst = 0;
  for (const std::uint64_t seed : {11u, 12u, 13u}) {
    plant.reset(seed);
    const Eigen::Vector3d wind_F(0.8, -0.5, 0.1), wind_M(0.01, 0.0, -0.02);
    REQUIRE(plant.set_wind(wind_F, wind_M));
    plant.step(plant.rotor_thrust_N(), Eigen::Vector3d::Zero());  // wind takes effect
    mj.sync(plant);
    REQUIRE(mj.model()->jnt_stiffness[1] == plant.joint_stiffness()(0));
    const Eigen::Vector4d hover = plant.rotor_thrust_N();
    for (int k = 0; k < 600; ++k) {  // 2 s
      const double t = k / 300.0;
      const Eigen::Vector4d thrust = hover * (1.0 + 0.02 * std::sin(3.0 * t));
      const Eigen::Vector3d tau(0.1 * std::sin(2 * t), -0.08, 0.01 * std::cos(4 * t));
      REQUIRE(plant.step(thrust, tau) == StepStatus::kOk);
      mj.step(thrust, tau);
      worst = std::max(worst, state_distance(plant.state(), mj.state()));
    }
  }
  std::printf("[mujoco] randomised models (3 seeds), wind, 2 s each: max state difference %.3g\n",
              worst);
  // As above: identical discretisation, round-off amplified by open-loop flight.
  CHECK(worst < 1e-8);
}
