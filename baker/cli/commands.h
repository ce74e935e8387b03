#pragma once

#include <CLI/CLI.hpp>

namespace mocapdb::baker {

// Each subcommand registers its options on the app and runs when parsed; returns the exit code.
void AddListCommand(CLI::App& app, int* exit_code);
void AddDatabaseCommands(CLI::App& app, int* exit_code);

}  // namespace mocapdb::baker
