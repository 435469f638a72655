// policy_tools: AEROMLP file utilities (init-time tooling; see docs/mlp.md); --help lists them.
//   policy_tools info FILE.amlp
//   policy_tools export-header FILE.amlp OUT.hpp NAMESPACE
//   policy_tools to-bf16 FILE.amlp OUT.amlp
//   policy_tools export-onnx FILE.amlp OUT.onnx [--io-csv IO.csv]
//   policy_tools import-onnx MODEL.onnx OUT.amlp [--golden-io IO.bin] [--goldens N]
//                [--action-low v0,v1,...] [--action-high v0,v1,...]
// export-onnx and import-onnx exist when built with Debian's libonnx-dev. Goldens come from a
// reference io file (u32 n, in, out; per sample f64 obs[in], mu[out], action[out]; e.g.
// make_fixtures.py); before writing, the tool re-evaluates them in double precision and refuses a
// mismatch.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp_format.hpp"
#ifdef AEROMANIP_HAVE_ONNX
#include "../cli_checks.hpp"
#include "onnx_export.hpp"
#include "onnx_import.hpp"
#endif

namespace {

// Double-precision forward of the file's policy (normalisation as rl_games, in double).
std::vector<double> forward_double(const aeromanip::MlpFileData& d,
                                   const std::vector<double>& obs) {
  std::vector<double> x = obs;
  if (d.has_normalization) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = (x[i] - d.obs_mean[i]) / std::sqrt(d.obs_var[i] + d.norm_eps);
      x[i] = std::min(std::max(x[i], -d.norm_clip), d.norm_clip);
    }
  }
  for (std::size_t l = 0; l + 1 < d.sizes.size(); ++l) {
    const std::size_t K = std::size_t(d.sizes[l]), R = std::size_t(d.sizes[l + 1]);
    std::vector<double> y(R);
    for (std::size_t r = 0; r < R; ++r) {
      double s = d.biases[l][r];
      for (std::size_t k = 0; k < K; ++k) s += d.weights[l][r * K + k] * x[k];
      if (l + 2 < d.sizes.size()) {
        switch (d.activation) {
          case aeromanip::Activation::kElu:
            s = s > 0 ? s : std::expm1(s);
            break;
          case aeromanip::Activation::kRelu:
            s = s > 0 ? s : 0.0;
            break;
          case aeromanip::Activation::kTanh:
            s = std::tanh(s);
            break;
          case aeromanip::Activation::kIdentity:
            break;
        }
      }
      y[r] = s;
    }
    x = y;
  }
  return x;
}

int info(const std::string& path) {
  aeromanip::MlpFileData d;
  const auto r = aeromanip::read_mlp_file(path, d);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message.c_str());
    return 1;
  }
  std::string sizes;
  for (std::size_t i = 0; i < d.sizes.size(); ++i)
    sizes += (i ? "-" : "") + std::to_string(d.sizes[i]);
  double worst = 0.0;
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    const auto y = forward_double(d, d.golden_inputs[g]);
    for (std::size_t i = 0; i < y.size(); ++i) {
      worst = std::max(worst, std::abs(y[i] - d.golden_outputs[g][i]) /
                                  std::max(1.0, std::abs(d.golden_outputs[g][i])));
    }
  }
  std::printf(
      "%s: AEROMLP v1, %s, activation %u, %s, normalisation %s (eps %g, clip %g), "
      "action scaling %s, %zu goldens (tolerance %g, double re-evaluation %.3g)\n",
      path.c_str(), sizes.c_str(), unsigned(d.activation), aeromanip::to_string(d.dtype),
      d.has_normalization ? "yes" : "no", d.norm_eps, d.norm_clip,
      d.has_action_scaling ? "yes" : "no", d.golden_inputs.size(), d.golden_tolerance, worst);
  return 0;
}

int export_header(const std::string& in, const std::string& out, const std::string& ns) {
  aeromanip::MlpFileData d;
  const auto r = aeromanip::read_mlp_file(in, d);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message.c_str());
    return 1;
  }
  const std::string base =
      in.substr(in.find_last_of('/') == std::string::npos ? 0 : in.find_last_of('/') + 1);
  const std::string text = aeromanip::export_cpp_header(d, ns, base);
  std::ofstream f(out, std::ios::binary);
  f << text;
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", out.c_str());
    return 1;
  }
  std::printf("wrote %s (%zu bytes)\n", out.c_str(), text.size());
  return 0;
}

// The same network with bfloat16 weights and biases; the goldens are re-evaluated in double on the
// rounded weights, so the file's golden check tests the bfloat16 evaluator against exactly the
// network it stores.
int to_bf16(const std::string& in, const std::string& out) {
  aeromanip::MlpFileData d;
  const auto r = aeromanip::read_mlp_file(in, d);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message.c_str());
    return 1;
  }
  if (d.dtype != aeromanip::MlpDtype::kFloat32) {
    std::fprintf(stderr, "%s: to-bf16 converts float32 files, this one is %s\n", in.c_str(),
                 aeromanip::to_string(d.dtype));
    return 1;
  }
  aeromanip::MlpFileData h = aeromanip::to_bfloat16_weights(d);
  double worst = 0.0;  // how far the rounded network moved the goldens (relative, as the check)
  for (std::size_t g = 0; g < h.golden_inputs.size(); ++g) {
    h.golden_outputs[g] = forward_double(h, h.golden_inputs[g]);
    for (std::size_t i = 0; i < h.golden_outputs[g].size(); ++i) {
      const double ref = d.golden_outputs[g][i];
      worst =
          std::max(worst, std::abs(h.golden_outputs[g][i] - ref) / std::max(1.0, std::abs(ref)));
    }
  }
  if (!aeromanip::write_mlp_file(out, h)) {
    std::fprintf(stderr, "cannot write %s\n", out.c_str());
    return 1;
  }
  std::printf("wrote %s: bfloat16 weights; goldens moved by up to %.3g (relative) from float32\n",
              out.c_str(), worst);
  return info(out);
}

#ifdef AEROMANIP_HAVE_ONNX
struct ImportOptions {
  std::string model, out, golden_io;
  std::size_t n_golden = 4;
  std::vector<double> low, high;
};

int import_onnx(const ImportOptions& o) {
  const std::string& golden_io = o.golden_io;
  const std::size_t n_golden = o.n_golden;
  const std::vector<double>& low = o.low;
  const std::vector<double>& high = o.high;
  aeromanip::MlpFileData d;
  auto r = policy_tools::import_onnx_mlp(o.model, d);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message.c_str());
    return 1;
  }
  if (!low.empty() || !high.empty()) {
    d.has_action_scaling = true;
    d.action_low = low;
    d.action_high = high;
  }
  d.golden_tolerance = d.dtype == aeromanip::MlpDtype::kFloat32 ? 1e-4 : 1e-9;
  if (!golden_io.empty()) {
    std::ifstream f(golden_io, std::ios::binary);
    std::uint32_t h[3] = {0, 0, 0};
    f.read(reinterpret_cast<char*>(h), sizeof(h));
    if (!f || h[1] != std::uint32_t(d.sizes.front()) || h[2] != std::uint32_t(d.sizes.back())) {
      std::fprintf(stderr, "%s: not a reference io file for this network\n", golden_io.c_str());
      return 1;
    }
    for (std::uint32_t s = 0; s < h[0] && s < n_golden; ++s) {
      std::vector<double> obs(h[1]), mu(h[2]), act(h[2]);
      f.read(reinterpret_cast<char*>(obs.data()), std::streamsize(8 * h[1]));
      f.read(reinterpret_cast<char*>(mu.data()), std::streamsize(8 * h[2]));
      f.read(reinterpret_cast<char*>(act.data()), std::streamsize(8 * h[2]));
      d.golden_inputs.push_back(obs);
      d.golden_outputs.push_back(mu);
    }
    double worst = 0.0;
    for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
      const auto y = forward_double(d, d.golden_inputs[g]);
      for (std::size_t i = 0; i < y.size(); ++i) {
        worst = std::max(worst, std::abs(y[i] - d.golden_outputs[g][i]) /
                                    std::max(1.0, std::abs(d.golden_outputs[g][i])));
      }
    }
    std::printf("goldens: %zu from %s, double re-evaluation error %.3g (tolerance %g)\n",
                d.golden_inputs.size(), golden_io.c_str(), worst, d.golden_tolerance);
    if (!(worst <= d.golden_tolerance)) {
      std::fprintf(stderr, "imported network does not reproduce the reference outputs\n");
      return 1;
    }
  } else {
    std::printf("warning: no --golden-io: the file carries no golden vectors\n");
  }
  r = aeromanip::validate_mlp_data(d);
  if (!r.ok() || !aeromanip::write_mlp_file(o.out, d)) {
    std::fprintf(stderr, "cannot write %s: %s\n", o.out.c_str(), r.message.c_str());
    return 1;
  }
  std::printf("wrote %s\n", o.out.c_str());
  return info(o.out);
}

// Export, then import the written model back and compare the two networks' clipped actions in
// double on the file's goldens (and on the golden inputs scaled by 3, beyond the normaliser's
// clip). The round trip changes only the normaliser's denominator, stored once rounded to the
// tensor type (import recovers var = denom^2 - eps), so the actions agree to about that rounding
// times the network's gain; refused above 1e-5 (float32) or 1e-12 (float64).
int export_onnx(const std::string& in, const std::string& out, const std::string& io_csv) {
  aeromanip::MlpFileData d;
  auto r = aeromanip::read_mlp_file(in, d);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message.c_str());
    return 1;
  }
  const std::string why = policy_tools::export_onnx_mlp(d, out);
  if (!why.empty()) {
    std::fprintf(stderr, "export-onnx: %s\n", why.c_str());
    return 1;
  }
  aeromanip::MlpFileData back;
  r = policy_tools::import_onnx_mlp(out, back);
  if (!r.ok()) {
    std::fprintf(stderr, "export-onnx: the written model does not import: %s\n", r.message.c_str());
    return 1;
  }
  if (back.sizes != d.sizes || back.activation != d.activation ||
      back.has_normalization != d.has_normalization) {
    std::fprintf(stderr, "export-onnx: the re-imported network differs in shape\n");
    return 1;
  }
  const auto clipped = [](std::vector<double> y) {
    for (double& v : y) v = std::min(1.0, std::max(-1.0, v));
    return y;
  };
  std::vector<std::vector<double>> inputs = d.golden_inputs;
  for (const auto& x : d.golden_inputs) {
    std::vector<double> big = x;
    for (double& v : big) v *= 3.0;
    inputs.push_back(big);
  }
  double worst = 0.0;
  std::ofstream csv;
  if (!io_csv.empty()) {
    csv.open(io_csv);
    csv.precision(17);
  }
  for (const auto& x : inputs) {
    const auto a = clipped(forward_double(d, x)), b = clipped(forward_double(back, x));
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
    if (csv.is_open()) {
      for (double v : x) csv << v << ',';
      for (std::size_t i = 0; i < a.size(); ++i) csv << a[i] << (i + 1 < a.size() ? ',' : '\n');
    }
  }
  const double tol = d.dtype == aeromanip::MlpDtype::kFloat64 ? 1e-12 : 1e-5;
  std::printf(
      "wrote %s (opset 13); re-imported: %zu inputs, largest action difference %.3g "
      "(limit %g)\n",
      out.c_str(), inputs.size(), worst, tol);
  if (inputs.empty()) std::printf("warning: the file has no goldens: nothing was compared\n");
  if (!(worst <= tol)) {
    std::fprintf(stderr, "export-onnx: the re-imported model does not reproduce the actions\n");
    return 1;
  }
  if (csv.is_open() && !csv) {
    std::fprintf(stderr, "cannot write %s\n", io_csv.c_str());
    return 1;
  }
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"policy_tools: AEROMLP weight-file utilities (docs/mlp.md)"};
  app.require_subcommand(1);
  std::string info_path;
  CLI::App* info_cmd = app.add_subcommand("info", "print a file's shape, dtype and golden check");
  info_cmd->add_option("file", info_path, "AEROMLP file")->required();
  std::string ex_in, ex_out, ex_ns;
  CLI::App* ex_cmd = app.add_subcommand(
      "export-header", "write a self-contained C++ header of constexpr arrays with load()");
  ex_cmd->add_option("file", ex_in, "AEROMLP file")->required();
  ex_cmd->add_option("out", ex_out, "header to write")->required();
  ex_cmd->add_option("namespace", ex_ns, "C++ namespace of the generated arrays")->required();
  std::string bf_in, bf_out;
  CLI::App* bf_cmd = app.add_subcommand(
      "to-bf16", "store a float32 file's weights as bfloat16 (goldens re-evaluated in double)");
  bf_cmd->add_option("file", bf_in, "float32 AEROMLP file")->required();
  bf_cmd->add_option("out", bf_out, "bfloat16 AEROMLP file to write")->required();
#ifdef AEROMANIP_HAVE_ONNX
  ImportOptions im;
  CLI::App* im_cmd = app.add_subcommand(
      "import-onnx", "convert a torch.onnx export of a dense actor into an AEROMLP file");
  im_cmd->add_option("model", im.model, "ONNX model")->required();
  im_cmd->add_option("out", im.out, "AEROMLP file to write")->required();
  im_cmd->add_option("--golden-io", im.golden_io,
                     "reference io file (u32 n, in, out; per sample f64 obs, mu, action)");
  im_cmd->add_option("--goldens", im.n_golden, "number of golden vectors taken from it")
      ->capture_default_str();
  im_cmd->add_option("--action-low", im.low, "action range, low end (comma-separated)")
      ->delimiter(',')
      ->check(aeromanip_apps::kFiniteNumber);
  im_cmd->add_option("--action-high", im.high, "action range, high end (comma-separated)")
      ->delimiter(',')
      ->check(aeromanip_apps::kFiniteNumber);
  std::string eo_in, eo_out, eo_csv;
  CLI::App* eo_cmd = app.add_subcommand(
      "export-onnx", "write an AEROMLP policy (normaliser included) as an ONNX model");
  eo_cmd->add_option("file", eo_in, "AEROMLP file")->required();
  eo_cmd->add_option("out", eo_out, "ONNX model to write")->required();
  eo_cmd->add_option("--io-csv", eo_csv,
                     "also write the compared inputs and the expected actions (one row each)");
#else
  app.footer("export-onnx and import-onnx are not built: libonnx-dev was not found.");
#endif
  CLI11_PARSE(app, argc, argv);
  if (info_cmd->parsed()) return info(info_path);
  if (ex_cmd->parsed()) return export_header(ex_in, ex_out, ex_ns);
  if (bf_cmd->parsed()) return to_bf16(bf_in, bf_out);
#ifdef AEROMANIP_HAVE_ONNX
  if (im_cmd->parsed()) return import_onnx(im);
  if (eo_cmd->parsed()) return export_onnx(eo_in, eo_out, eo_csv);
#endif
  return 2;
}
