#include "cli_common.h"

#include <iostream>

namespace terranav::cli {

void PrintLine(const std::string& line) { std::cout << line << '\n'; }

}  // namespace terranav::cli
