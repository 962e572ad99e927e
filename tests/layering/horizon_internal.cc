// Must not compile: horizon/internal/detect_stages.h is internal to its module
// (tests/layering/CMakeLists.txt).
#include "horizon/internal/detect_stages.h"

int main() { return 0; }
