#pragma once
// Header-only or compiled: how otrack's non-template code reaches a program.
//
// By default otrack is header-only: every function is inline in the headers, and a program
// that includes them compiles them in each of its files. Linking the CMake target
// otrack::compiled instead (which defines OTRACK_COMPILED) takes the heaviest non-template
// parts (SE(3) helpers, camera and tool files, the sphere and planar pose stages, the ArUco
// extractor, the Kalman and IMU filters, the synthetic renderer) from
// a small static library built once, the way {fmt} and spdlog offer it: the headers then
// declare those functions only, and a tracker's translation unit compiles in a fraction of
// the time (docs/results.md, "Compile time"). Templates (pipelines, fused stages) stay in
// the headers either way, so a pipeline is still resolved and inlined in the user's code.

#if defined(OTRACK_COMPILED) && !defined(OTRACK_BUILDING_COMPILED)
#define OTRACK_HEADER_DEFINITIONS 0  // declarations here, definitions in libotrack_compiled
#else
#define OTRACK_HEADER_DEFINITIONS 1
#endif

#if defined(OTRACK_COMPILED)
#define OTRACK_INLINE  // defined once, in the library
#else
#define OTRACK_INLINE inline
#endif
