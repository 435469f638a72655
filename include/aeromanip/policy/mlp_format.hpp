#pragma once
// The AEROMLP weight format of the static MLP policy (policy/mlp.hpp), one include for all of it.
// INIT TIME ONLY: these headers use std::string, std::vector and <fstream> and must not be called
// on a control path; the evaluator they fill (MlpPolicy) is heap-free. The parts:
//   policy/mlp_load_error.hpp     MlpLoadError, to_string(), MlpLoadResult
//   policy/mlp_codec.hpp          magic, version, little-endian byte codec, mlp_crc32()
//   policy/mlp_file_data.hpp      MlpDtype, MlpFileData, validate_mlp_data()
//   policy/mlp_file_io.hpp        parse_mlp_bytes(), read_mlp_file(), serialize_mlp(),
//                                 write_mlp_file() (the byte layout is documented there)
//   policy/mlp_golden.hpp         the golden check (heap-free; also used by generated headers)
//   policy/mlp_load.hpp           load_policy(), load_policy_file(), golden_error()
//   policy/mlp_header_export.hpp  export_cpp_header()

#include "aeromanip/policy/mlp_codec.hpp"
#include "aeromanip/policy/mlp_file_data.hpp"
#include "aeromanip/policy/mlp_file_io.hpp"
#include "aeromanip/policy/mlp_golden.hpp"
#include "aeromanip/policy/mlp_header_export.hpp"
#include "aeromanip/policy/mlp_load.hpp"
#include "aeromanip/policy/mlp_load_error.hpp"
