#pragma once
// Command-line checks shared by the example apps (CLI11). CLI11's numeric range validators let
// NaN through (every comparison with NaN is false), so a number option that must be a number
// also carries kFiniteNumber: `--lr nan` is then refused at parse time with a message.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace aeromanip_apps {

/// Accepts a finite floating-point number (also each element of a vector option).
inline const CLI::Validator kFiniteNumber(
    [](std::string& s) -> std::string {
      double v = 0.0;
      if (!CLI::detail::lexical_cast(s, v) || !std::isfinite(v))
        return "expected a finite number, not '" + s + "'";
      return std::string();
    },
    "FINITE");

}  // namespace aeromanip_apps
