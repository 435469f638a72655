// sim::BatchStepper / step_batch: two threads give bit-identical results to a serial loop.
#include <catch2/catch.hpp>

#include <vector>

#include "aeromanip/sim/batch.hpp"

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
    thrust[static_cast<std::size_t>(i)] = Eigen::Vector4f::Constant(7.0f + 0.05f * static_cast<float>(i));
    tau[static_cast<std::size_t>(i)] = Eigen::Vector3f(0.1f, -0.05f, 0.01f * static_cast<float>(i % 3));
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
