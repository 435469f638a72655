#pragma once
// MuJoCo plant adapter: the same aerial manipulator as sim::Plant, simulated by MuJoCo 2.2.2
// (mj_step) instead of our multibody code, with the same step() interface, so any controller of
// this project can be run on it (and the tests can compare the two engines).
//
// What is shared and what is MuJoCo's:
//  - the model is written by sim::write_mjcf() from the reference plant's (randomised) model,
//    and sync_model() rewrites every numeric field that randomisation or grasp()/release() can
//    change (link offsets, masses, inertias, joint stiffness/damping, payload) at run time;
//  - the rotor lag (FirstOrderMotors), the rotor wrench, the joint actuator limits/droop and the
//    soft end stops are our code (sim/actuators.hpp), applied through xfrc_applied (base, at its
//    CoM = {B} origin, world frame) and qfrc_applied (joints), in the same order as sim::Plant:
//    motors advance first, then one mj_step per physics sub-step;
//  - joint springs and damping are MuJoCo's (jnt_stiffness, dof_damping; the Euler integrator
//    treats damping implicitly, as sim::Plant does); gravity, M, bias, integration are MuJoCo's.
// Conventions checked by tests/sim/test_mujoco.cpp: free-joint qpos = (p_WB, w, x, y, z),
// qvel = (v_WB in {W}, omega_B in {B}), matching sim::PlantState.
// Not for a control path: construction allocates (mjModel/mjData, an mjVFS on the heap).

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cstring>
#include <memory>
#include <string>

#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/sim/actuators.hpp"
#include "aeromanip/sim/mjcf.hpp"
#include "aeromanip/sim/plant.hpp"

namespace aeromanip {
namespace mujoco_adapter {

/// Load an MJCF string through MuJoCo's virtual file system. Returns nullptr and fills error.
inline mjModel* load_mjcf_string(const std::string& xml, std::string& error) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "aeromanip.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    error = "mj_makeEmptyFileVFS failed";
    return nullptr;
  }
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1000] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (!m) error = err;
  return m;
}

template <int N = 3>
class MujocoPlant {
 public:
  using Ref = sim::Plant<double, N>;
  using State = sim::PlantState<double, N>;
  using JointVector = Eigen::Matrix<double, N, 1>;
  using ThrustVector = Eigen::Matrix<double, 4, 1>;
  static constexpr int kNv = 6 + N;
  using VectorNv = Eigen::Matrix<double, kNv, 1>;
  using MatrixNv = Eigen::Matrix<double, kNv, kNv>;

  /// Builds the MuJoCo model from the reference plant's current model; ok() tells success.
  explicit MujocoPlant(const Ref& ref, sim::MjcfOptions opt = sim::MjcfOptions())
      : motors_(ref.motor_params()), opt_(opt) {
    opt_.timestep_s = ref.params().control_dt_s / ref.params().physics_substeps;
    opt_.rk4 = ref.params().integrator == sim::Integrator::kRk4;
    xml_ = sim::write_mjcf(ref.platform(), ref.model(), opt_);
    m_ = load_mjcf_string(xml_, error_);
    if (!m_) return;
    d_ = mj_makeData(m_);
    base_ = mj_name2id(m_, mjOBJ_BODY, "base");
    payload_ = mj_name2id(m_, mjOBJ_BODY, "payload");
    for (int i = 0; i < N; ++i)
      link_[static_cast<std::size_t>(i)] =
          mj_name2id(m_, mjOBJ_BODY, ("link" + std::to_string(i + 1)).c_str());
    substeps_ = ref.params().physics_substeps;
    sync(ref);
  }
  ~MujocoPlant() {
    if (d_) mj_deleteData(d_);
    if (m_) mj_deleteModel(m_);
  }
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  bool ok() const { return m_ != nullptr && d_ != nullptr; }
  const std::string& error() const { return error_; }
  const std::string& xml() const { return xml_; }
  mjModel* model() { return m_; }
  mjData* data() { return d_; }

  /// Copy the reference plant's model, state, motor state, commands and wind.
  void sync(const Ref& ref) {
    sync_model(ref);
    set_state(ref.state());
    motors_ = FirstOrderMotors<double, 4>(ref.motor_params());
    motors_.reset(ref.rotor_thrust_N());
    wind_force_W_ = ref.wind_force_W();
    wind_moment_B_ = ref.params().wind.mean_moment_B;
    last_thrust_ = ref.last_thrust_cmd();
    last_torque_ = ref.last_torque_cmd();
    stop_k_ = ref.params().joint_stop_stiffness_Nm_per_rad;
    stop_d_ = ref.params().joint_stop_damping_Nms_per_rad;
    d_->time = ref.time_s();
  }

  /// Rewrite the numeric model fields from the reference plant (randomisation, payload).
  void sync_model(const Ref& ref) {
    platform_ = ref.platform();
    const auto& mb = ref.model();
    set_body_inertia(base_, mb.base);
    for (int i = 0; i < N; ++i) {
      const auto& j = mb.arm.joints[static_cast<std::size_t>(i)];
      const SE3<double> T = i == 0 ? mb.arm.T_B_mount * j.T_parent_joint : j.T_parent_joint;
      set_body_pose(link_[static_cast<std::size_t>(i)], T);
      set_body_inertia(link_[static_cast<std::size_t>(i)], j.link);
      const int jid = m_->body_jntadr[link_[static_cast<std::size_t>(i)]];
      m_->jnt_stiffness[jid] = ref.joint_stiffness()(i);
      m_->dof_damping[m_->jnt_dofadr[jid]] = ref.joint_damping()(i);
      m_->qpos_spring[m_->jnt_qposadr[jid]] = 0.0;
    }
    set_body_pose(payload_, mb.arm.T_last_E);
    if (mb.payload_attached) {
      set_body_inertia(payload_, mb.payload);
    } else {
      clear_body_inertia(payload_);
    }
    update_subtree_mass();
  }

  void set_state(const State& s) {
    mju_copy3(d_->qpos, s.p_WB.data());
    d_->qpos[3] = s.q_WB.w();
    d_->qpos[4] = s.q_WB.x();
    d_->qpos[5] = s.q_WB.y();
    d_->qpos[6] = s.q_WB.z();
    for (int i = 0; i < N; ++i) d_->qpos[7 + i] = s.q(i);
    mju_copy3(d_->qvel, s.v_WB.data());
    mju_copy3(d_->qvel + 3, s.omega_B.data());
    for (int i = 0; i < N; ++i) d_->qvel[6 + i] = s.q_dot(i);
    mj_forward(m_, d_);
  }

  State state() const {
    State s;
    s.p_WB = Eigen::Vector3d(d_->qpos[0], d_->qpos[1], d_->qpos[2]);
    s.q_WB = Eigen::Quaterniond(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
    for (int i = 0; i < N; ++i) s.q(i) = d_->qpos[7 + i];
    s.v_WB = Eigen::Vector3d(d_->qvel[0], d_->qvel[1], d_->qvel[2]);
    s.omega_B = Eigen::Vector3d(d_->qvel[3], d_->qvel[4], d_->qvel[5]);
    for (int i = 0; i < N; ++i) s.q_dot(i) = d_->qvel[6 + i];
    return s;
  }

  /// MuJoCo's M(q) (mj_fullM) and qfrc_bias as its last mj_forward/mj_step computed them (after
  /// set_state(), the current state). Const reads of mjData: unlike sim::Plant's
  /// compute_mass_matrix()/compute_bias(), nothing is evaluated here.
  MatrixNv mass_matrix() const {
    Eigen::Matrix<double, kNv, kNv, Eigen::RowMajor> M;
    mj_fullM(m_, M.data(), d_->qM);
    return M;
  }
  VectorNv bias() const { return Eigen::Map<const VectorNv>(d_->qfrc_bias); }

  /// One control period: commands held, physics_substeps mj_step calls. Non-finite commands
  /// are replaced by the last good ones (as sim::Plant) and reported.
  sim::StepStatus step(const ThrustVector& thrust_cmd_N, const JointVector& torque_cmd_Nm) {
    sim::StepStatus st = sim::StepStatus::kOk;
    if (thrust_cmd_N.allFinite())
      last_thrust_ = thrust_cmd_N;
    else
      st = sim::StepStatus::kInputRejected;
    if (torque_cmd_Nm.allFinite())
      last_torque_ = torque_cmd_Nm;
    else
      st = sim::StepStatus::kInputRejected;
    const double h = m_->opt.timestep;
    for (int k = 0; k < substeps_; ++k) {
      motors_.step(last_thrust_, h);
      apply_forces();
      mj_step(m_, d_);
    }
    return st;
  }

  /// Attach / drop a payload (inertia in {E}), changing the MuJoCo model at run time.
  void grasp(const LinkInertia<double>& payload_E) {
    set_body_inertia(payload_, payload_E);
    update_subtree_mass();
  }
  void release() {
    clear_body_inertia(payload_);
    update_subtree_mass();
  }

  const ThrustVector& rotor_thrust_N() const { return motors_.thrust_N(); }
  /// Wind held constant by the adapter (the reference plant's gust process is not mirrored).
  void set_wind(const Eigen::Vector3d& force_W, const Eigen::Vector3d& moment_B) {
    wind_force_W_ = force_W;
    wind_moment_B_ = moment_B;
  }

 private:
  void apply_forces() {
    mju_zero(d_->xfrc_applied, 6 * m_->nbody);
    mju_zero(d_->qfrc_applied, m_->nv);
    const sim::Wrench<double> w = sim::rotor_wrench_B(platform_, motors_.thrust_N());
    Eigen::Quaterniond q(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
    const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
    const Eigen::Vector3d f = R * w.force + wind_force_W_;
    const Eigen::Vector3d n = R * (w.moment + wind_moment_B_);
    mju_copy3(d_->xfrc_applied + 6 * base_, f.data());
    mju_copy3(d_->xfrc_applied + 6 * base_ + 3, n.data());
    for (int i = 0; i < N; ++i) {
      const auto& a = platform_.joint_actuators[static_cast<std::size_t>(i)];
      const auto& j = platform_.arm.joints[static_cast<std::size_t>(i)];
      const double qi = d_->qpos[7 + i], qd = d_->qvel[6 + i];
      d_->qfrc_applied[6 + i] =
          sim::joint_actuator_torque(a, last_torque_(i), qd) +
          sim::joint_limit_torque(qi, qd, j.lower_rad, j.upper_rad, stop_k_, stop_d_);
    }
  }
  void set_body_pose(int b, const SE3<double>& T) {
    mju_copy3(m_->body_pos + 3 * b, T.translation().data());
    const Eigen::Quaterniond q(T.rotation());
    m_->body_quat[4 * b] = q.w();
    m_->body_quat[4 * b + 1] = q.x();
    m_->body_quat[4 * b + 2] = q.y();
    m_->body_quat[4 * b + 3] = q.z();
  }
  void set_body_inertia(int b, const LinkInertia<double>& L) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(L.inertia_com_kgm2);
    Eigen::Matrix3d V = es.eigenvectors();
    if (V.determinant() < 0) V.col(2) = -V.col(2);
    const Eigen::Quaterniond q(V);
    m_->body_mass[b] = L.mass_kg;
    mju_copy3(m_->body_ipos + 3 * b, L.com_m.data());
    m_->body_iquat[4 * b] = q.w();
    m_->body_iquat[4 * b + 1] = q.x();
    m_->body_iquat[4 * b + 2] = q.y();
    m_->body_iquat[4 * b + 3] = q.z();
    mju_copy3(m_->body_inertia + 3 * b, es.eigenvalues().data());
  }
  void clear_body_inertia(int b) {
    m_->body_mass[b] = 0;
    mju_zero3(m_->body_ipos + 3 * b);
    mju_zero3(m_->body_inertia + 3 * b);
  }
  void update_subtree_mass() {
    for (int b = 0; b < m_->nbody; ++b) m_->body_subtreemass[b] = m_->body_mass[b];
    for (int b = m_->nbody - 1; b > 0; --b)
      m_->body_subtreemass[m_->body_parentid[b]] += m_->body_subtreemass[b];
  }

  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::string xml_, error_;
  int base_ = -1, payload_ = -1;
  std::array<int, static_cast<std::size_t>(N)> link_{};
  int substeps_ = 1;
  PlatformParams<double, N> platform_;
  FirstOrderMotors<double, 4> motors_;
  sim::MjcfOptions opt_;
  ThrustVector last_thrust_ = ThrustVector::Zero();
  JointVector last_torque_ = JointVector::Zero();
  Eigen::Vector3d wind_force_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d wind_moment_B_ = Eigen::Vector3d::Zero();
  double stop_k_ = 20.0, stop_d_ = 0.2;
};

}  // namespace mujoco_adapter
}  // namespace aeromanip
