// SE(3): group identities, the exponential against Eigen's general matrix exponential of the 4x4
// twist matrix (unsupported/MatrixFunctions, an independent algorithm), log round trips, adjoint,
// and the pose error.
#include <catch2/catch.hpp>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "aeromanip/geometry/se3.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

namespace {
template <typename S>
SE3<S> random_pose(S max_angle = kPi<S>) {
  const Vector3<S> phi =
      aeromanip_test::random_axis<S>() * aeromanip_test::uniform<S>(S(0), max_angle);
  return SE3<S>(so3_exp(phi), aeromanip_test::uniform_vector<S, 3>(S(-2), S(2)));
}
}  // namespace

TEMPLATE_TEST_CASE("SE3 composition, inverse and action", "[se3]", float, double) {
  using S = TestType;
  const S e = S(64) * std::numeric_limits<S>::epsilon();
  for (int i = 0; i < 1000; ++i) {
    const SE3<S> A = random_pose<S>(), B = random_pose<S>(), C = random_pose<S>();
    const Vector3<S> x = aeromanip_test::uniform_vector<S, 3>(S(-1), S(1));
    CHECK_NEAR_MAT((A * A.inverse()).matrix(), (Eigen::Matrix<S, 4, 4>::Identity()), e);
    CHECK_NEAR_MAT(((A * B) * C).matrix(), (A * (B * C)).matrix(), e);
    CHECK_NEAR_MAT((A * B).matrix(), (A.matrix() * B.matrix()), e);
    const Eigen::Matrix<S, 4, 1> xh(x(0), x(1), x(2), S(1));
    CHECK_NEAR_MAT(A * x, (A.matrix() * xh).template head<3>(), e);
    CHECK_NEAR_MAT(A.rotate(x), A.rotation() * x, 0);
    CHECK_NEAR_MAT(SE3<S>(A.quaternion(), A.translation()).matrix(), A.matrix(), e);
  }
}

TEST_CASE("SE3::exp equals the 4x4 matrix exponential", "[se3]") {
  for (double angle : {0.0, 1e-9, 1e-4, 0.03, 0.5, 2.0, 3.1}) {
    for (int i = 0; i < 100; ++i) {
      Vector6<double> xi;
      xi << aeromanip_test::uniform_vector<double, 3>(-2, 2),
          aeromanip_test::random_axis<double>() * angle;
      Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
      X.topLeftCorner<3, 3>() = hat(xi.tail<3>());
      X.topRightCorner<3, 1>() = xi.head<3>();
      const Eigen::Matrix4d expected = X.exp();  // Pade approximant with scaling and squaring
      INFO("angle " << angle);
      CHECK_NEAR_MAT(SE3d::exp(xi).matrix(), expected, 1e-13);
    }
  }
}

TEMPLATE_TEST_CASE("SE3 log inverts exp", "[se3]", float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (S angle : {S(0), S(1e-7), S(1e-3), S(0.5), S(2), S(3)}) {
    for (int i = 0; i < 200; ++i) {
      Vector6<S> xi;
      xi << aeromanip_test::uniform_vector<S, 3>(S(-2), S(2)),
          aeromanip_test::random_axis<S>() * angle;
      INFO("angle " << angle);
      // Jl^-1 amplifies the translation error by up to ~1/(2 pi - t): bound 512 eps at t = 3.
      CHECK_NEAR_MAT(SE3<S>::exp(xi).log(), xi, 512 * eps);
    }
  }
  for (int i = 0; i < 1000; ++i) {
    const SE3<S> T = random_pose<S>(S(3.1));
    CHECK_NEAR_MAT(SE3<S>::exp(T.log()).matrix(), T.matrix(), 512 * eps);
  }
}

TEMPLATE_TEST_CASE("adjoint transports twists: T exp(xi) T^-1 = exp(Ad(T) xi)", "[se3]", float,
                   double) {
  using S = TestType;
  for (int i = 0; i < 500; ++i) {
    const SE3<S> T = random_pose<S>();
    Vector6<S> xi;
    xi << aeromanip_test::uniform_vector<S, 3>(S(-1), S(1)),
        aeromanip_test::uniform_vector<S, 3>(S(-1), S(1));
    const Vector6<S> xi_A = T.adjoint() * xi;
    CHECK_NEAR_MAT((T * SE3<S>::exp(xi) * T.inverse()).matrix(), SE3<S>::exp(xi_A).matrix(),
                   256 * std::numeric_limits<S>::epsilon());
  }
}

TEMPLATE_TEST_CASE("pose_error", "[se3]", float, double) {
  using S = TestType;
  const SE3<S> C(so3_exp(Vector3<S>(S(0), S(0), S(0.5))), Vector3<S>(S(1), S(2), S(3)));
  const Vector3<S> d_local(S(0.1), S(-0.2), S(0.05));
  const SE3<S> G(C.rotation() * so3_exp(d_local), Vector3<S>(S(1.3), S(1.6), S(3.0)));
  const auto e = pose_error(C, G);
  CHECK_NEAR_MAT(e.position, Vector3<S>(S(0.3), S(-0.4), S(0)),
                 8 * std::numeric_limits<S>::epsilon());
  CHECK(e.position_norm == Approx(S(0.5)));
  CHECK_NEAR_MAT(e.rotation, d_local, 64 * std::numeric_limits<S>::epsilon());
  CHECK(e.angle == Approx(d_local.norm()));
  const auto zero = pose_error(G, G);
  CHECK(zero.position_norm == S(0));
  CHECK(zero.angle == Approx(S(0)).margin(8 * std::numeric_limits<S>::epsilon()));
}

TEMPLATE_TEST_CASE("SE3 operations do not allocate, and the finiteness check", "[se3]", float,
                   double) {
  using S = TestType;
  const SE3<S> A = random_pose<S>(), B = random_pose<S>();
  aeromanip_test::AllocationGuard guard;
  const SE3<S> C = A * B.inverse();
  const Vector6<S> xi = C.log();
  const SE3<S> D = SE3<S>::exp(xi);
  const auto e = pose_error(A, D);
  CHECK(guard.count() == 0);
  CHECK(e.angle >= S(0));
  CHECK(D.is_finite());
  SE3<S> bad = A;
  bad.translation()(1) = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(bad.is_finite());
}
