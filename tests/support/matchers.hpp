#pragma once
// Matrix comparison for Catch2 v2 that prints both sides and the largest deviation on failure.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <sstream>
#include <string>

namespace aeromanip_test {

template <typename DerivedA, typename DerivedB>
inline bool near_abs(const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b,
                     double tol, std::string* msg) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    if (msg) *msg = "size mismatch";
    return false;
  }
  const double err = (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
  if (err <= tol && a.allFinite() && b.allFinite()) return true;
  if (msg) {
    std::ostringstream os;
    os.precision(17);
    os << "max |a - b| = " << err << " > tol " << tol << "\na =\n" << a << "\nb =\n" << b;
    *msg = os.str();
  }
  return false;
}

}  // namespace aeromanip_test

/// CHECK that two Eigen expressions agree element-wise within an absolute tolerance.
#define CHECK_NEAR_MAT(a, b, tol)                                                      \
  do {                                                                                 \
    std::string aeromanip_msg_;                                                        \
    const bool aeromanip_ok_ =                                                         \
        aeromanip_test::near_abs((a), (b), static_cast<double>(tol), &aeromanip_msg_); \
    INFO(aeromanip_msg_);                                                              \
    CHECK(aeromanip_ok_);                                                              \
  } while (false)

/// REQUIRE variant.
#define REQUIRE_NEAR_MAT(a, b, tol)                                                    \
  do {                                                                                 \
    std::string aeromanip_msg_;                                                        \
    const bool aeromanip_ok_ =                                                         \
        aeromanip_test::near_abs((a), (b), static_cast<double>(tol), &aeromanip_msg_); \
    INFO(aeromanip_msg_);                                                              \
    REQUIRE(aeromanip_ok_);                                                            \
  } while (false)
