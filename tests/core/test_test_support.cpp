// The allocation guard is the evidence behind every "allocation-free" claim, so it is tested
// itself: it must see operator new, std containers and Eigen's dynamic allocations.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <memory>
#include <vector>

#include "support/alloc_counter.hpp"

namespace {
// Keeps the compiler from eliding a new/delete pair (clang does, as C++14 allows).
template <typename T>
void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}
}  // namespace

TEST_CASE("AllocationGuard counts every kind of heap allocation", "[core][support]") {
  if (!aeromanip_test::allocation_counting_enabled()) {
    WARN("allocation counting is off in sanitizer builds");
    return;
  }
  {
    aeromanip_test::AllocationGuard g;
    auto p = std::make_unique<int>(3);
    escape(p.get());
    CHECK(g.count() >= 1);
    CHECK(*p == 3);
  }
  {
    aeromanip_test::AllocationGuard g;
    std::vector<double> v(100, 1.0);
    escape(v.data());
    CHECK(g.count() >= 1);
    CHECK(v.size() == 100);
  }
  {
    aeromanip_test::AllocationGuard g;
    Eigen::MatrixXd m(20, 20);
    m.setOnes();
    escape(m.data());
    CHECK(g.count() >= 1);
    CHECK(m.sum() == 400.0);
  }
  {
    aeromanip_test::AllocationGuard g;
    Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity();
    const double s = (m * m).trace();
    CHECK(g.count() == 0);
    CHECK(s == 6.0);
  }
}
