// The sections of the report, one source file each, and what they share: reading the stage
// outputs. Each section opens with a parse step (the stage's JSON summary to a struct) and
// then writes its tables and figures from that struct.
#pragma once

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "smc/common/csv.h"
#include "stage.h"

namespace smc::report {

// A JSON file; InputError naming it when it is not valid JSON.
nlohmann::json read_json(const std::filesystem::path& path);

// j[key] when it is a number, else `fallback`.
double num(const nlohmann::json& j, const char* key, double fallback = NAN);

// The column `name` of a table (empty when absent).
std::vector<double> column(const CsvTable& table, const std::string& name);

// Joint names of a SPEC §7-style table: the suffixes of `prefix.<joint>` columns.
std::vector<std::string> joints_of(const CsvTable& table, const std::string& prefix);

// The identification in folder `dir` (identification.yaml, *.fit.csv) with its summary
// dir/../<name>.json: the models compared, the chosen model's parameters and derived
// constants, and one figure per log.
std::string identification_section(Stage& stage, const std::filesystem::path& dir,
                                   const std::string& name);

// dir/tune.json and the checkpoints in dir/tune: costs, convergence, held-out errors.
std::string tuning_section(Stage& stage, const std::filesystem::path& dir);

// dir/compare.json and dir/compare/<controller>.csv: every controller on one scenario.
std::string compare_section(Stage& stage, const std::filesystem::path& dir);

// dir/deploy.json and its log: the deployment on the bus.
std::string deploy_section(Stage& stage, const std::filesystem::path& dir);

}  // namespace smc::report
