// mocapdb: the offline tool over the importers (and, later, the baker and the database).

#include <iostream>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"mocapdb: lossless, searchable motion-capture databases"};
  app.require_subcommand(1);
  int exit_code = 0;
  mocapdb::baker::AddListCommand(app, &exit_code);
  mocapdb::baker::AddDatabaseCommands(app, &exit_code);
  mocapdb::baker::AddQueryCommand(app, &exit_code);
  mocapdb::baker::AddBenchQueryCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    // The libraries report errors as Status; what still throws is the standard library's own
    // (out of memory, a file system call): a message and a failed exit, not an abort.
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
