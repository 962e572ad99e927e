// Must compile: the control case of tests/layering/CMakeLists.txt (public headers only).
#include "terranav/gpu/selftest.h"
#include "terranav/horizon/detect.h"
#include "terranav/stereo/stereo_matcher.h"

int main() { return terranav::stereo::StereoMatcherOptions{}.num_disparities > 0 ? 0 : 1; }
