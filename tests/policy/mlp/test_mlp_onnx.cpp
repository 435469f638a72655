// ONNX import (examples/policy_tools/onnx_import.cpp): the torch.onnx export of the small policy
// (normaliser Sub/Div/Clip + Gemm/Elu layers) must give the same network as our AEROMLP file,
// and match PyTorch within the a-priori bound of mlp_test_support.hpp.
#include <catch2/catch.hpp>
#include <memory>

#include "aeromanip/policy/mlp_format.hpp"
#include "mlp_test_support.hpp"
#include "onnx_import.hpp"

using aeromanip::Activation;

TEST_CASE("ONNX import of the torch.onnx small policy matches PyTorch", "[policy][mlp][onnx]") {
  aeromanip::MlpFileData onnx, file;
  const auto r = policy_tools::import_onnx_mlp(mlp_test::data_path("small_f32.onnx"), onnx);
  INFO(r.message);
  REQUIRE(r.ok());
  REQUIRE(aeromanip::read_mlp_file(mlp_test::data_path("small_f32.amlp"), file).ok());
  CHECK(onnx.sizes == file.sizes);
  CHECK(onnx.activation == Activation::kElu);
  CHECK(onnx.dtype == aeromanip::MlpDtype::kFloat32);
  REQUIRE(onnx.has_normalization);
  CHECK(onnx.norm_clip == 5.0);
  // Weights and means are bit-identical; the variance comes back from the folded denominator.
  CHECK(onnx.weights == file.weights);
  CHECK(onnx.biases == file.biases);
  for (std::size_t i = 0; i < onnx.obs_mean.size(); ++i) {
    CHECK(onnx.obs_mean[i] == double(float(file.obs_mean[i])));
    const float d_onnx = std::sqrt(float(onnx.obs_var[i]) + 1e-5f);
    const float d_file = std::sqrt(float(file.obs_var[i]) + 1e-5f);
    // one float rounding of denom^2 - eps and back
    CHECK(std::abs(d_onnx - d_file) <= 2.0f * std::numeric_limits<float>::epsilon() * d_file);
  }

  using Policy = aeromanip::MlpPolicy<float, Activation::kElu, 33, 64, 64, 10>;
  auto policy = std::make_unique<Policy>();
  REQUIRE(aeromanip::load_policy(onnx, *policy).ok());  // no goldens in a bare import
  const auto samples = mlp_test::read_io("small_io_f32.bin");
  REQUIRE(samples.size() == 64);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    Policy::InputVector o;
    for (int i = 0; i < 33; ++i) o(i) = float(samples[s].obs[std::size_t(i)]);
    const auto mu = policy->mu(o);
    const auto e = mlp_test::forward_error_bound<float>(file, samples[s].obs);
    const auto sigma = mlp_test::forward_error_sigma<float>(file, samples[s].obs);
    for (int i = 0; i < 10; ++i) {
      // 2 e_L as for the AEROMLP path, plus the denominator's extra rounding: a relative 2 eps
      // in x_n, carried through the network's 1-Lipschitz activations by |W| (bounded by e_L's
      // own |W| growth: we add e_L once more).
      const double tol = 3.0 * e[std::size_t(i)];
      INFO("sample " << s << " output " << i);
      const double err = std::abs(double(mu(i)) - samples[s].mu[std::size_t(i)]);
      CHECK(err <= tol);
      // Tight statistical check as for the AEROMLP path; the reconstructed denominator may differ
      // by one rounding (a relative u in x_n, within the 2 u^2 / 3 variance already counted).
      CHECK(err <= 8.0 * std::sqrt(2.0) * sigma[std::size_t(i)]);
    }
  }
}

TEST_CASE("ONNX import rejects what it cannot represent", "[policy][mlp][onnx]") {
  aeromanip::MlpFileData d;
  CHECK(policy_tools::import_onnx_mlp(mlp_test::data_path("missing.onnx"), d).error ==
        aeromanip::MlpLoadError::kCannotOpen);
  // An AEROMLP file is not an ONNX protobuf.
  CHECK_FALSE(policy_tools::import_onnx_mlp(mlp_test::data_path("small_f32.amlp"), d).ok());
}
