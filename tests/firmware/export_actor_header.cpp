// Build-time tool: turns an AEROMLP file into the constexpr C++ header the firmware image
// compiles in (aeromanip::export_cpp_header; no file system on the target).
//   firmware_export_header IN.amlp OUT.hpp NAMESPACE
#include <cstdio>
#include <fstream>
#include <string>

#include "aeromanip/policy/mlp_format.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: firmware_export_header IN.amlp OUT.hpp NAMESPACE\n");
    return 2;
  }
  aeromanip::MlpFileData d;
  const aeromanip::MlpLoadResult r = aeromanip::read_mlp_file(argv[1], d);
  if (!r.ok()) {
    std::fprintf(stderr, "firmware_export_header: %s: %s\n", argv[1], r.message.c_str());
    return 1;
  }
  const std::string in = argv[1];
  const std::string name = in.substr(in.find_last_of('/') + 1);
  const std::string text = aeromanip::export_cpp_header(d, argv[3], name);
  std::ofstream out(argv[2], std::ios::binary);
  out << text;
  return (text.empty() || !out) ? 1 : 0;
}
