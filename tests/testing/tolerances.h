// Every parity and accuracy tolerance of the test suite, in one place. Shader headers quote the
// entry they are held to. Integer stages are exact; float stages have a written bound.
#pragma once

namespace terranav::testing {

// --- parity (CPU reference vs Vulkan on the same input) ---
inline constexpr int kCensusExact = 0;  // census codes: bit-exact

// --- accuracy (against analytic truth or an independent oracle) ---
inline constexpr double kDistortionRoundTripPx = 1e-9;  // Project(Unproject(p)) vs p
inline constexpr double kRigidRoundTripM = 1e-12;       // (a*b) * inverse(b) vs a

}  // namespace terranav::testing
