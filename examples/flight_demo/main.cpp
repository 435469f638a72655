// flight_demo: the composed flight controller flying the coupled multibody plant, with each of
// the three inner loops under the same outer loop, and the estimator in the paper's literal form
// (raw tau(t - L), no actuator model) as a fourth row. The vehicle holds a gripper goal, grasps a
// payload in flight, moves to a second goal with it, releases it and returns; the table reports
// base and end-effector errors per phase.
//
// The outer loop is the model-based baseline of pipeline/model_based_outer_loop.hpp, not a
// trained policy. Sensors are on (mocap 120 Hz with latency and noise, gyro bias and noise,
// quantised encoders). Plant, sensors and controller run in double by default, --float for float.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../cli_checks.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "aeromanip/sim/environment.hpp"
#include "aeromanip/sim/flight_measurement.hpp"

namespace {

using namespace aeromanip;

struct Phase {
  const char* name;
  double t_end_s;
  Eigen::Vector3d p_goal;
  Eigen::Vector3d rpy_goal_deg;
};

struct PhaseStats {
  double ee_rms_m = 0, ee_max_m = 0, ori_rms_deg = 0, base_att_rms_deg = 0, tilt_max_deg = 0;
  double saturated_fraction = 0;
  int n = 0, n_settled = 0, n_sat = 0;
};

struct RunResult {
  std::string inner_loop;
  std::vector<PhaseStats> phases;
  bool finite = true;
};

template <typename Scalar, typename Inner>
RunResult fly(const char* name, const std::vector<Phase>& phases, double payload_kg, double grasp_s,
              double release_s, std::uint64_t seed, bool randomize, bool ideal_sensors,
              const std::string& trace_path, bool literal = false) {
  std::FILE* trace = trace_path.empty() ? nullptr : std::fopen(trace_path.c_str(), "w");
  if (trace)
    std::fprintf(trace,
                 "t,ee_err,ori_err_deg,roll,pitch,yaw,roll_d,pitch_d,yaw_d,q1,q2,q3,q1_d,q2_d,q3_d,"
                 "tau_x,tau_y,tau_z,tau_q1,tau_q2,tau_q3,T1,T2,T3,T4,status\n");
  using Outer = ModelBasedOuterLoop<Scalar, 3>;
  using Pipe = FlightController<Inner, Outer>;
  const PlatformParams<Scalar, 3> platform = default_platform<Scalar>();

  sim::PlantParams<Scalar, 3> pp;
  pp.platform = platform;
  pp.randomization.enabled = randomize;
  pp.randomization.payload_at_reset = false;
  pp.randomization.position_centre_m = Vector3<Scalar>(0, 0, Scalar(1.5));
  sim::Environment<Scalar, 3> env(pp, sim::SensorParams<Scalar>());
  env.reset(seed);

  typename Outer::Params op;
  op.arm = platform.arm;
  op.action = default_action_params(platform.arm);
  Outer outer(op);
  typename Pipe::Params params = Pipe::default_params(platform);
  if (literal) set_paper_literal_estimator(params);  // the estimator as the paper writes it
  Pipe pipe(params, outer);
  pipe.arm();

  RunResult r;
  r.inner_loop = name;
  r.phases.resize(phases.size());
  const double dt = 1.0 / 300.0;
  std::size_t k = 0;
  bool grasped = false, released = false;
  for (int tick = 0; k < phases.size(); ++tick) {
    const double t = tick * dt;
    if (t >= phases[k].t_end_s) {
      ++k;
      if (k >= phases.size()) break;
    }
    if (!grasped && t >= grasp_s && payload_kg > 0) {
      env.plant().grasp(Scalar(payload_kg));
      grasped = true;
    }
    if (!released && t >= release_s && grasped) {
      env.plant().release();
      released = true;
    }
    const Phase& ph = phases[k];
    const SE3<Scalar> T_WG = goal_from_position_rpy<Scalar>(
        ph.p_goal.template cast<Scalar>(),
        (ph.rpy_goal_deg * (kPi<double> / 180.0)).template cast<Scalar>());
    const auto m = ideal_sensors ? sim::measurement_from_state(env.plant().state())
                                 : sim::measurement_from_readings(env.readings());
    const auto& out = pipe.step(m, T_WG);
    if (!out.rotor_thrust_N.allFinite() || !out.joint_torque_Nm.allFinite()) r.finite = false;
    env.step(out.rotor_thrust_N, out.joint_torque_Nm);

    // Errors against the TRUE state.
    const auto& x = env.plant().state();
    const SE3<Scalar> T_WE = env.plant().end_effector_pose();
    const double e_ee = static_cast<double>((T_WE.translation() - T_WG.translation()).norm());
    const double e_ori = static_cast<double>(
        geodesic_angle(Quaternion<Scalar>(T_WE.rotation()), Quaternion<Scalar>(T_WG.rotation())));
    const Matrix3<Scalar> R = x.q_WB.toRotationMatrix();
    const double tilt =
        std::acos(std::min(1.0, static_cast<double>(R(2, 2)))) * 180.0 / kPi<double>;
    if (trace && tick % 3 == 0) {
      const auto& tl = pipe.telemetry();
      const Vector3<Scalar> rpy = euler_zyx_from_rotation(R);
      const Vector3<Scalar> rpy_d = euler_zyx_from_rotation(tl.reference.R_WB_d);
      std::fprintf(trace, "%.4f,%.4f,%.2f", t, e_ee, e_ori * 180 / kPi<double>);
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(rpy(i)));
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(rpy_d(i)));
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(x.q(i)));
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(tl.reference.theta_d(i)));
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(tl.inner.torque_B_Nm(i)));
      for (int i = 0; i < 3; ++i) std::fprintf(trace, ",%.4f", double(tl.inner.joint_torque_Nm(i)));
      for (int i = 0; i < 4; ++i) std::fprintf(trace, ",%.3f", double(out.rotor_thrust_N(i)));
      std::fprintf(trace, ",%u\n", out.status.bits);
    }
    PhaseStats& s = r.phases[k];
    ++s.n;
    s.ee_max_m = std::max(s.ee_max_m, e_ee);
    s.tilt_max_deg = std::max(s.tilt_max_deg, tilt);
    if (out.status.has(FlightFlag::kInnerLoopSaturated) ||
        out.status.has(FlightFlag::kAllocationSaturated))
      ++s.n_sat;
    const double t_start = k == 0 ? 0.0 : phases[k - 1].t_end_s;
    if (t >= t_start + 0.5 * (ph.t_end_s - t_start)) {  // second half of the phase: settled
      ++s.n_settled;
      s.ee_rms_m += e_ee * e_ee;
      s.ori_rms_deg += e_ori * e_ori;
      // Base attitude tracking: the true attitude against the inner loop's reference R_WB_d.
      const double e_att =
          static_cast<double>(geodesic_angle(R, pipe.telemetry().reference.R_WB_d));
      s.base_att_rms_deg += e_att * e_att;
    }
  }
  if (trace) std::fclose(trace);
  for (auto& s : r.phases) {
    if (s.n_settled > 0) {
      s.ee_rms_m = std::sqrt(s.ee_rms_m / s.n_settled);
      s.ori_rms_deg = std::sqrt(s.ori_rms_deg / s.n_settled) * 180.0 / kPi<double>;
      s.base_att_rms_deg = std::sqrt(s.base_att_rms_deg / s.n_settled) * 180.0 / kPi<double>;
    }
    s.saturated_fraction = s.n > 0 ? double(s.n_sat) / s.n : 0.0;
  }
  return r;
}

template <typename T>
struct template_type_tag {
  using type = T;
};

std::string trace_name(const std::string& prefix, const char* tag) {
  return prefix.empty() ? std::string() : prefix + "_" + tag + ".csv";
}

struct Options {
  double payload_kg, grasp_s, release_s;
  std::uint64_t seed;
  bool randomize, ideal_sensors;
  std::string trace_prefix;
};

/// The three inner loops under the same outer loop, on identical plants and seeds, and the
/// estimator in the paper's literal form (raw tau(t - L), set_paper_literal_estimator).
template <typename S>
std::vector<RunResult> fly_all(const std::vector<Phase>& phases, const Options& o) {
  const auto run = [&](auto tag, const char* name, const char* file_tag, bool literal = false) {
    using Inner = typename decltype(tag)::type;
    return fly<S, Inner>(name, phases, o.payload_kg, o.grasp_s, o.release_s, o.seed, o.randomize,
                         o.ideal_sensors, trace_name(o.trace_prefix, file_tag), literal);
  };
  template_type_tag<DelayEstimatorController<S, 3>> tde;
  template_type_tag<IndiController<S, 3>> indi;
  template_type_tag<CascadedPidController<S, 3>> pid;
  return {run(tde, "delay estimator (ours)", "tde"), run(indi, "INDI + joint PID", "indi"),
          run(pid, "cascaded PID", "pid"),
          run(tde, "estimator, paper's form", "tde-literal", true)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Closed-loop flight of the composed controller on the coupled plant, per inner loop"};
  double payload_kg = 0.4;
  std::uint64_t seed = 1;
  bool randomize = false, use_float = false, ideal = false;
  std::string json_path, trace_prefix;
  app.add_option("--payload", payload_kg, "payload grasped in flight [kg]")
      ->check(CLI::Range(0.0, 1.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--seed", seed, "plant/sensor seed");
  app.add_flag("--randomize", randomize, "domain-randomised plant (link scale, motor lag, joints)");
  app.add_flag("--float", use_float, "run controller and plant in float");
  app.add_flag("--ideal-sensors", ideal, "feed the true state instead of the sensor readings");
  app.add_option("--json", json_path, "write the table as JSON to FILE");
  app.add_option("--trace", trace_prefix, "write per-tick CSV traces to PREFIX_<loop>.csv");
  CLI11_PARSE(app, argc, argv);

  const std::vector<Phase> phases = {
      {"hold A", 3.0, {0.45, 0.0, 1.25}, {0, 0, 0}},
      {"grasped, move to B", 7.0, {-0.1, 0.5, 1.45}, {-15, 20, 40}},
      {"released, back to A", 10.0, {0.45, 0.0, 1.25}, {0, 0, 0}},
  };
  const double grasp_s = 3.0, release_s = 7.0;
  Options opt{payload_kg, grasp_s, release_s, seed, randomize, ideal, trace_prefix};
  const std::vector<RunResult> results =
      use_float ? fly_all<float>(phases, opt) : fly_all<double>(phases, opt);
  std::printf("flight_demo: payload %.2f kg grasped at %.0f s, released at %.0f s; %s plant, %s\n",
              payload_kg, grasp_s, release_s, randomize ? "randomised" : "nominal",
              use_float ? "float" : "double");
  std::printf(
      "errors of the true gripper pose (ee) and of the base attitude against the inner loop's\n"
      "reference (base att); rms over the second half of each phase\n\n");
  std::printf("%-24s %-22s %10s %10s %11s %12s %9s %6s\n", "inner loop", "phase", "ee rms cm",
              "ee max cm", "ee ori deg", "base att deg", "tilt max", "sat %");
  nlohmann::json j = nlohmann::json::array();
  bool all_finite = true;
  for (const auto& r : results) {
    all_finite = all_finite && r.finite;
    for (std::size_t k = 0; k < phases.size(); ++k) {
      const auto& s = r.phases[k];
      std::printf("%-24s %-22s %10.2f %10.2f %11.2f %12.2f %9.1f %6.1f\n", r.inner_loop.c_str(),
                  phases[k].name, 100 * s.ee_rms_m, 100 * s.ee_max_m, s.ori_rms_deg,
                  s.base_att_rms_deg, s.tilt_max_deg, 100 * s.saturated_fraction);
      j.push_back({{"inner_loop", r.inner_loop},
                   {"phase", phases[k].name},
                   {"ee_rms_m", s.ee_rms_m},
                   {"ee_max_m", s.ee_max_m},
                   {"orientation_rms_deg", s.ori_rms_deg},
                   {"base_attitude_rms_deg", s.base_att_rms_deg},
                   {"tilt_max_deg", s.tilt_max_deg},
                   {"saturated_fraction", s.saturated_fraction}});
    }
  }
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << nlohmann::json{{"payload_kg", payload_kg}, {"seed", seed}, {"rows", j}}.dump(2) << "\n";
  }
  return all_finite ? 0 : 1;
}
