#pragma once
// One full 100 Hz policy step for bench_policy: observation (forward kinematics + packing,
// policy/observation.hpp) -> rl_games normalisation + paper actor (policy/mlp.hpp) -> clip +
// rescale to physical commands (policy/action.hpp, default ranges), all in float.
#include <memory>
#include <random>
#include <vector>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/observation.hpp"

struct PolicyStepBench {
  template <class Weights>
  explicit PolicyStepBench(const Weights& W)
      : arm(aeromanip::default_arm<float>()),
        params(aeromanip::default_action_params(arm)),
        actor(std::make_unique<aeromanip::PaperActorf>()) {
    for (int l = 0; l < 4; ++l) {
      actor->network().set_layer(l, W.w[std::size_t(l)].data(), W.b[std::size_t(l)].data());
    }
    std::mt19937 g(3u);
    std::uniform_real_distribution<double> m(-0.5, 0.5), v(0.05, 2.0);
    std::vector<double> mean(33), var(33);
    for (int i = 0; i < 33; ++i) {
      mean[std::size_t(i)] = m(g);
      var[std::size_t(i)] = v(g);
    }
    actor->normalizer().set(mean.data(), var.data());
    state.T_WB = aeromanip::SE3<float>(
        aeromanip::rotation_from_euler_zyx(aeromanip::Vector3<float>(0.05f, -0.03f, 0.4f)),
        aeromanip::Vector3<float>(0.3f, -0.2f, 1.5f));
    state.v_WB = aeromanip::Vector3<float>(0.2f, 0.1f, -0.05f);
    state.omega_B = aeromanip::Vector3<float>(0.01f, -0.02f, 0.1f);
    state.theta_rad = Eigen::Vector3f(0.3f, -0.6f, 0.2f);
    state.theta_dot_rad_s = Eigen::Vector3f(0.1f, 0.0f, -0.1f);
    goal = aeromanip::goal_from_position_rpy(aeromanip::Vector3<float>(1.0f, 0.5f, 1.2f),
                                             aeromanip::Vector3<float>(0.0f, 0.2f, 0.5f));
  }

  void run() {
    const auto obs = aeromanip::build_observation(arm, state, goal);
    const aeromanip::PaperActorf::ActionVector mu = actor->mu(obs.o);
    action = aeromanip::decode_action(params, mu);
    asm volatile("" : : "g"(&action) : "memory");
  }

  /// The same step without the network (mu = 0): observation + decode overhead alone.
  void run_without_mlp() {
    const auto obs = aeromanip::build_observation(arm, state, goal);
    asm volatile("" : : "g"(&obs) : "memory");
    action = aeromanip::decode_action(params, aeromanip::PaperActorf::ActionVector::Zero().eval());
    asm volatile("" : : "g"(&action) : "memory");
  }

  aeromanip::ArmModel<float, 3> arm;
  aeromanip::ActionParams<float, 3> params;
  std::unique_ptr<aeromanip::PaperActorf> actor;
  aeromanip::PolicyState<float, 3> state;
  aeromanip::SE3<float> goal;
  aeromanip::DecodedAction<float, 3> action;
};
