// Generates the recorded closed-loop trace the firmware replay uses: the host simulation
// (sim::Environment, double, nominal platform, no randomisation, default sensor noise with a fixed
// seed) flown by the float firmware_step() (the composed flight controller) at 300 Hz, with a
// documented goal schedule:
//   t in [0, 1) s   goal = where the end effector sits with the base at the start position
//                   (0, 0, 1.5) m, yaw 0, in the stimulus posture (firmware_step.cpp): the arm
//                   moves from 0 to that posture while the base holds;
//   t in [1, 2) s   goal + (0.3, -0.2, 0.2) m, yaw 0.3 rad: a step the base has to fly;
//   t in [2, 4) s   back to the first goal.
// The measurement of every tick (what firmware_step() read) is written as a trace
// (trace_format.hpp). The flight must stay bounded and settle on the goal, and six all-NaN
// measurements after it must be flagged and give finite commands, or no trace is written:
//   make_trace OUT.trace
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/sim/environment.hpp"
#include "firmware_step.hpp"
#include "trace_format.hpp"

namespace {

using namespace aeromanip;

void put_u32(std::vector<unsigned char>& b, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<unsigned char>((v >> (8 * k)) & 0xFFu));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_trace OUT.trace\n");
    return 2;
  }
  constexpr int kTicks = 1200;  // 4 s at 300 Hz
  constexpr std::uint64_t kSeed = 7;
  sim::PlantParams<double, 3> pp;
  pp.randomization.enabled = false;
  sim::SensorParams<double> sp;
  // The joint encoders without bus latency (the default is 3 ms, one 300 Hz period, with which
  // this flight settles four times further from the joint posture: docs/firmware.md).
  sp.joint_latency_s = 0.0;
  if (pp.validate() != nullptr || sp.validate(pp.control_dt_s, 32) != nullptr) {
    std::fprintf(stderr, "make_trace: invalid simulation parameters\n");
    return 1;
  }
  sim::Environment<double, 3> env(pp, sp);
  env.reset(kSeed);
  if (!aeromanip_fw::firmware_init()) {
    std::fprintf(stderr, "make_trace: the actor's goldens do not reproduce\n");
    return 1;
  }

  // Goal 0: the end effector in the stimulus posture (0.3, -0.5, 0.2) rad below the start position.
  const ArmModel<double, 3> arm = pp.platform.arm;
  const Vector3<double> p_start = env.plant().state().p_WB;
  const SE3<double> T_WB0(Matrix3<double>::Identity(), p_start);
  const Vector3<double> goal0 =
      forward_kinematics(arm, T_WB0, Eigen::Vector3d(0.3, -0.5, 0.2)).T_WE.translation();
  const Vector3<double> goal_step(0.3, -0.2, 0.2);
  constexpr double kYawStep = 0.3;

  std::vector<unsigned char> file;
  for (char c : aeromanip_fw::kTraceMagic) file.push_back(static_cast<unsigned char>(c));
  put_u32(file, aeromanip_fw::kTraceVersion);
  put_u32(file, static_cast<std::uint32_t>(aeromanip_fw::kSampleFloats));
  put_u32(file, static_cast<std::uint32_t>(kTicks));
  put_u32(file, 3u);

  double max_tilt = 0.0, max_thrust = 0.0;
  aeromanip_fw::FirmwareSample last{};
  for (int k = 0; k < kTicks; ++k) {
    const double t = k * pp.control_dt_s;
    const bool stepped = t >= 1.0 && t < 2.0;
    const Vector3<double> goal = stepped ? Vector3<double>(goal0 + goal_step) : goal0;
    const double yaw = stepped ? kYawStep : 0.0;
    const auto& r = env.readings();
    aeromanip_fw::FirmwareSample s{};
    for (int i = 0; i < 3; ++i) {
      s.p_WB_m[i] = static_cast<float>(r.p_WB(i));
      s.v_WB_m_s[i] = static_cast<float>(r.v_WB(i));
      s.omega_B_rad_s[i] = static_cast<float>(r.omega_B(i));
      s.theta_rad[i] = static_cast<float>(r.q(i));
      s.theta_dot_rad_s[i] = static_cast<float>(r.q_dot(i));
      s.goal_p_WG_m[i] = static_cast<float>(goal(i));
    }
    s.q_WB[0] = static_cast<float>(r.q_WB.w());
    s.q_WB[1] = static_cast<float>(r.q_WB.x());
    s.q_WB[2] = static_cast<float>(r.q_WB.y());
    s.q_WB[3] = static_cast<float>(r.q_WB.z());
    s.goal_rpy_rad[2] = static_cast<float>(yaw);
    last = s;
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(&s);
    file.insert(file.end(), bytes, bytes + sizeof(s));

    const aeromanip_fw::FirmwareCommands c = aeromanip_fw::firmware_step(s);
    const Eigen::Vector4d thrust(c.rotor_thrust_N[0], c.rotor_thrust_N[1], c.rotor_thrust_N[2],
                                 c.rotor_thrust_N[3]);
    const Eigen::Vector3d tau(c.joint_torque_Nm[0], c.joint_torque_Nm[1], c.joint_torque_Nm[2]);
    if (env.step(thrust, tau) != sim::StepStatus::kOk) {
      std::fprintf(stderr, "make_trace: the plant rejected a step at tick %d\n", k);
      return 1;
    }
    const auto& x = env.plant().state();
    const double cos_tilt = x.q_WB.toRotationMatrix()(2, 2);
    max_tilt = std::max(max_tilt, std::acos(std::min(1.0, std::max(-1.0, cos_tilt))));
    max_thrust = std::max(max_thrust, thrust.maxCoeff());
  }
  // Settled at the end (2 s after the goal returned): the base near its start, joints near the
  // stimulus posture. Bounds: a few centimetres and degrees, far tighter than a diverged flight.
  const auto& x = env.plant().state();
  const double pos_err = (x.p_WB - p_start).norm();
  const double joint_err = (x.q - Eigen::Vector3d(0.3, -0.5, 0.2)).cwiseAbs().maxCoeff();
  std::printf(
      "make_trace: %d ticks, final base error %.4f m, joint error %.4f rad, "
      "max tilt %.3f rad, max rotor command %.2f N\n",
      kTicks, pos_err, joint_err, max_tilt, max_thrust);
  if (!(pos_err < 0.05) || !(joint_err < 0.05) || !(max_tilt < 0.8)) {
    std::fprintf(stderr, "make_trace: the flight did not settle; no trace written\n");
    return 1;
  }
  // Bad input after the flight: measurements that are NaN in every field (the goal kept) are
  // flagged as bad measurements and every command stays finite (the controller holds).
  aeromanip_fw::FirmwareSample bad = last;
  float* fields = reinterpret_cast<float*>(&bad);
  for (int i = 0; i < 19; ++i) fields[i] = std::nanf("");
  const std::uint32_t bad_bit = static_cast<std::uint32_t>(FlightFlag::kBadMeasurement)
                                << aeromanip_fw::kStatusFlightShift;
  for (int k = 0; k < 6; ++k) {
    const aeromanip_fw::FirmwareCommands c = aeromanip_fw::firmware_step(bad);
    bool finite = true;
    for (float v : c.rotor_thrust_N) finite = finite && std::isfinite(v);
    for (float v : c.joint_torque_Nm) finite = finite && std::isfinite(v);
    if (!finite || (c.status & bad_bit) == 0u) {
      std::fprintf(stderr, "make_trace: a NaN measurement gave %s; no trace written\n",
                   finite ? "no bad-measurement flag" : "a non-finite command");
      return 1;
    }
  }
  std::FILE* f = std::fopen(argv[1], "wb");
  if (f == nullptr || std::fwrite(file.data(), 1, file.size(), f) != file.size() ||
      std::fclose(f) != 0) {
    std::fprintf(stderr, "make_trace: cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
