// A documented test-only hook (docs/security.md, "Test hooks"): with PROMANIM_TEST_STOP_AT set to a
// comma-separated list of point names, promanim stops itself (SIGSTOP) each time it reaches one of
// them. A test waits for the stop (waitpid WUNTRACED), does what it needs at a known point of the run
// (sends SIGINT, runs a second batch, kills it with SIGKILL), then continues it (SIGCONT). This gives
// the signal and crash tests a deterministic handle on time: no sleep decides when a signal lands.
//
// Points: the stages as --verbose times them ("read profile and rig", "decode", "analyse",
// "schedule", "bake", "write"), each reached when the stage is done, and "writing": inside every
// atomic write, when the temporary file exists and holds part of its data but is not yet in place.
// Unset (the normal case) the hook costs one getenv per point.
#pragma once

namespace promanim {

void test_stop_point(const char* point) noexcept;

}  // namespace promanim
