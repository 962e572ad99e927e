// Must not compile: stereo/internal/stages.h is internal to its module
// (tests/layering/CMakeLists.txt).
#include "stereo/internal/stages.h"

int main() { return 0; }
