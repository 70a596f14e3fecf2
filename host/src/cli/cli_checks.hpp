// Checks of CLI option values whose messages name the fix: CLI11's PositiveNumber says
// "Value 0 not in range 0.000000 to 1.79769e+308" (with the whole number spelled out),
// which neither says that 0 is refused nor what to give instead.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

namespace drape::cli {

// An integer >= 1 (steps, intervals).
inline CLI::Validator positive_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::size_t used = 0;
        long long value = 0;
        try {
          value = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0) return "must be a whole number >= 1, got " + text;
        if (value < 1) return "must be >= 1, got " + text;
        return {};
      },
      "INT>=1");
}

// A finite number > 0 (lengths).
inline CLI::Validator positive_length() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::size_t used = 0;
        double value = 0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0) return "must be a number > 0, got " + text;
        if (!(value > 0) || !std::isfinite(value)) return "must be a finite number > 0, got " + text;
        return {};
      },
      "NUMBER>0");
}

}  // namespace drape::cli
