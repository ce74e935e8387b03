#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mocapdb/runtime/search.h"

namespace mocapdb::baker {

// Each subcommand registers its options on the app and runs when parsed; returns the exit code.
void AddListCommand(CLI::App& app, int* exit_code);
void AddDatabaseCommands(CLI::App& app, int* exit_code);
void AddQueryCommand(CLI::App& app, int* exit_code);
void AddBenchQueryCommand(CLI::App& app, int* exit_code);

// Prints "error: <message>" on stderr; returns the exit code 1.
int Fail(const runtime::Status& s);

// "content=walk take=001": labels as the text tables print them.
std::string JoinLabels(const std::vector<runtime::Label>& labels);

// "LHand,RHand,,," into the five end-effector names (an empty name: the name heuristic).
runtime::Status ParseEndEffectors(const std::string& text,
                                  std::array<std::string, runtime::kEndEffectorCount>* names);
// "--up-axis": empty or "auto" leaves it unset (decided from the motion), else a signed axis.
runtime::Status ParseUpAxisOption(const std::string& text, std::optional<runtime::UpAxis>* up);

// Shared by `query` and `bench query`: the search options as flags (--method unless null).
void AddSearchOptions(CLI::App* cmd, runtime::SearchOptions* options, std::string* method);

}  // namespace mocapdb::baker
