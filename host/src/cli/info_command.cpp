#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "backends/registry.hpp"
#include "cli/commands.hpp"

namespace drape::cli {

namespace {

int info_command(bool json) {
  const auto backends = probe_backends();
  if (json) {
    nlohmann::ordered_json out;
    out["backends"] = nlohmann::ordered_json::array();
    for (const auto& b : backends)
      out["backends"].push_back({{"name", b.name}, {"available", b.available}, {"devices", b.devices}, {"reason", b.reason}});
    fmt::print("{}\n", out.dump(2));
    return 0;
  }
  for (const auto& b : backends) {
    fmt::print("{:<7} {}\n", b.name, b.available ? "available" : "not available: " + b.reason);
    for (const auto& d : b.devices) fmt::print("        device: {}\n", d);
  }
  fmt::print("auto -> {}\n", to_string(resolve_backend(BackendKind::Auto)));
  return 0;
}

}  // namespace

Subcommand add_info_command(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("info", "List the backends and devices found, and why one is missing");
  cmd->add_flag("--json", *json, "Print {\"backends\": [...]} as JSON");
  return {cmd, [json] { return info_command(*json); }};
}

}  // namespace drape::cli
