// Must not compile: gpu/recorder.h is internal to its module (tests/layering/CMakeLists.txt).
#include "gpu/recorder.h"

int main() { return 0; }
