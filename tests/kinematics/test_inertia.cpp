// kinematics/inertia.hpp against closed forms (a uniform rod and box about a corner) and against
// the definition I_o = sum m_k (|r_k|^2 1 - r_k r_k^T) evaluated directly over point masses.
#include <catch2/catch.hpp>

#include "aeromanip/kinematics/inertia.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

namespace {
// Inertia about the origin of point masses m at positions r, by the definition.
template <typename S, std::size_t K>
Matrix3<S> point_mass_inertia(S m, const std::array<Vector3<S>, K>& r) {
  Matrix3<S> I = Matrix3<S>::Zero();
  for (const auto& p : r) I += m * (p.squaredNorm() * Matrix3<S>::Identity() - p * p.transpose());
  return I;
}
}  // namespace

TEMPLATE_TEST_CASE("parallel-axis theorem: closed forms", "[kinematics][inertia]", float, double) {
  using S = TestType;
  SECTION("thin rod about its end: m L^2 / 12 + m (L/2)^2 = m L^2 / 3") {
    const S m = S(0.8), L = S(0.5);
    const Matrix3<S> I_c = Vector3<S>(S(0), m * L * L / S(12), m * L * L / S(12)).asDiagonal();
    const Vector3<S> d(L / S(2), S(0), S(0));  // CoM seen from the end
    const Matrix3<S> I_end = inertia_about_point(I_c, m, d);
    const Matrix3<S> ref = Vector3<S>(S(0), m * L * L / S(3), m * L * L / S(3)).asDiagonal();
    // A handful of flops on O(0.1) values: a few epsilon.
    CHECK_NEAR_MAT(I_end, ref, S(16) * std::numeric_limits<S>::epsilon());
  }
  SECTION("uniform box about a corner") {
    const S m = S(2), a = S(0.3), b = S(0.2), c = S(0.1);
    const Matrix3<S> I_c = Vector3<S>(m * (b * b + c * c) / S(12), m * (a * a + c * c) / S(12),
                                      m * (a * a + b * b) / S(12))
                               .asDiagonal();
    const Vector3<S> d(a / S(2), b / S(2), c / S(2));
    Matrix3<S> ref;  // textbook: diagonal m (b^2 + c^2) / 3, products -m a b / 4
    ref << m * (b * b + c * c) / S(3), -m * a * b / S(4), -m * a * c / S(4),  //
        -m * a * b / S(4), m * (a * a + c * c) / S(3), -m * b * c / S(4),     //
        -m * a * c / S(4), -m * b * c / S(4), m * (a * a + b * b) / S(3);
    CHECK_NEAR_MAT(inertia_about_point(I_c, m, d), ref, S(16) * std::numeric_limits<S>::epsilon());
    // The term alone is what the theorem adds, zero along d.
    CHECK_NEAR_MAT(parallel_axis_term(m, d) * d, Vector3<S>::Zero(),
                   S(16) * std::numeric_limits<S>::epsilon());
  }
  SECTION("zero offset and zero mass add nothing") {
    const Matrix3<S> I_c = Vector3<S>(S(1), S(2), S(3)).asDiagonal();
    CHECK(inertia_about_point(I_c, S(5), Vector3<S>::Zero()) == I_c);
    CHECK(inertia_about_point(I_c, S(0), Vector3<S>(S(1), S(2), S(3))) == I_c);
  }
}

TEMPLATE_TEST_CASE("parallel axis and rotation agree with point-mass sums", "[kinematics][inertia]",
                   float, double) {
  using S = TestType;
  aeromanip_test::rng(41);
  for (int trial = 0; trial < 20; ++trial) {
    // Eight equal point masses at random positions around a random centre.
    const S m_k = aeromanip_test::uniform<S>(S(0.05), S(0.5));
    const Vector3<S> centre = aeromanip_test::uniform_vector<S, 3>(S(-1), S(1));
    std::array<Vector3<S>, 8> r;    // about the origin
    std::array<Vector3<S>, 8> r_c;  // about their centre of mass
    Vector3<S> com = Vector3<S>::Zero();
    for (auto& p : r) {
      p = centre + aeromanip_test::uniform_vector<S, 3>(S(-0.3), S(0.3));
      com += p / S(8);
    }
    for (std::size_t k = 0; k < 8; ++k) r_c[k] = r[k] - com;
    const S m = S(8) * m_k;
    const Matrix3<S> I_c = point_mass_inertia(m_k, r_c);
    const Matrix3<S> I_o = point_mass_inertia(m_k, r);
    // O(1) values through ~30 flops each side: 1e3 epsilon.
    CHECK_NEAR_MAT(inertia_about_point(I_c, m, com), I_o, aeromanip_test::tol<S>());
    // Rotating every point by R_AB gives R I R^T.
    const Matrix3<S> R = aeromanip_test::random_quaternion<S>().toRotationMatrix();
    std::array<Vector3<S>, 8> r_rot;
    for (std::size_t k = 0; k < 8; ++k) r_rot[k] = R * r[k];
    CHECK_NEAR_MAT(rotate_inertia(R, I_o), point_mass_inertia(m_k, r_rot),
                   aeromanip_test::tol<S>());
  }
}
