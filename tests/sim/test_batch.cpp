// sim::BatchStepper / step_batch: two threads give bit-identical results to a serial loop.
#include <catch2/catch.hpp>
#include <vector>

#include "aeromanip/sim/batch.hpp"
#include "aeromanip/sim/environment.hpp"

using namespace aeromanip;
using namespace aeromanip::sim;

TEST_CASE("Batch stepping on 2 threads equals serial stepping bit for bit", "[sim][batch]") {
  const int n = 37;  // odd: uneven chunks
  PlantParams<float, 3> pp;
  std::vector<Plant<float, 3>> par(static_cast<std::size_t>(n), Plant<float, 3>(pp));
  std::vector<Plant<float, 3>> ser = par;
  std::vector<Eigen::Vector4f> thrust(static_cast<std::size_t>(n));
  std::vector<Eigen::Vector3f> tau(static_cast<std::size_t>(n));
  std::vector<StepStatus> st(static_cast<std::size_t>(n), StepStatus::kStateRejected);
  for (int i = 0; i < n; ++i) {
    par[static_cast<std::size_t>(i)].reset(static_cast<std::uint64_t>(100 + i));
    ser[static_cast<std::size_t>(i)].reset(static_cast<std::uint64_t>(100 + i));
    thrust[static_cast<std::size_t>(i)] =
        Eigen::Vector4f::Constant(7.0f + 0.05f * static_cast<float>(i));
    tau[static_cast<std::size_t>(i)] =
        Eigen::Vector3f(0.1f, -0.05f, 0.01f * static_cast<float>(i % 3));
  }
  BatchStepper pool(2);
  REQUIRE(pool.threads() == 2);
  for (int k = 0; k < 20; ++k) {
    step_batch(pool, par.data(), thrust.data(), tau.data(), st.data(), n);
    for (auto& p : ser) (void)p;
    for (std::size_t i = 0; i < ser.size(); ++i) ser[i].step(thrust[i], tau[i]);
  }
  for (std::size_t i = 0; i < ser.size(); ++i) {
    CHECK(st[i] == StepStatus::kOk);
    CHECK(par[i].state().p_WB == ser[i].state().p_WB);
    CHECK(par[i].state().q_WB.coeffs() == ser[i].state().q_WB.coeffs());
    CHECK(par[i].state().q_dot == ser[i].state().q_dot);
  }
  // The lambda overload covers every index exactly once.
  std::vector<int> hits(1000, 0);
  auto f = [&hits](int b, int e) {
    for (int i = b; i < e; ++i) ++hits[static_cast<std::size_t>(i)];
  };
  pool.parallel_for(1000, f);
  for (int h : hits) CHECK(h == 1);
}

TEST_CASE("Environment: plant + sensors replay by seed, batch-steppable", "[sim][batch][env]") {
  PlantParams<double, 3> pp;
  SensorParams<double> sp;
  REQUIRE(sp.validate(pp.control_dt_s, 32) == nullptr);
  std::vector<Environment<double, 3>> envs(4, Environment<double, 3>(pp, sp));
  std::vector<Eigen::Vector4d> thrust(4);
  std::vector<Eigen::Vector3d> tau(4, Eigen::Vector3d(0.05, 0, 0));
  for (std::size_t i = 0; i < envs.size(); ++i) {
    envs[i].reset(i < 2 ? 5u : 6u);  // 0 and 1 identical, 2 and 3 identical
    thrust[i] = envs[i].plant().rotor_thrust_N();
  }
  BatchStepper pool(2);
  int fresh = 0;
  for (int k = 0; k < 30; ++k) {
    step_batch(pool, envs.data(), thrust.data(), tau.data(), static_cast<StepStatus*>(nullptr), 4);
    fresh += envs[0].readings().mocap_fresh ? 1 : 0;
  }
  CHECK(envs[0].readings().p_WB == envs[1].readings().p_WB);
  CHECK(envs[0].readings().omega_B == envs[1].readings().omega_B);
  CHECK(envs[2].readings().q == envs[3].readings().q);
  CHECK(envs[0].plant().state().p_WB != envs[2].plant().state().p_WB);
  // 30 updates at 300 Hz = 0.1 s: 12 mocap frames (the first one delivered after the latency).
  CHECK(fresh >= 11);
  CHECK(fresh <= 12);
  // The readings track the truth within noise + latency (5 ms at < 1 m/s: a few mm).
  CHECK((envs[0].readings().p_WB - envs[0].plant().state().p_WB).norm() < 0.02);
}
