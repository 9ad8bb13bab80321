// Catch2's runner for every stage's tests (one test file per stage, tagged by stage), with the one thing
// Catch2 2.13 lacks: a test case can report itself *skipped*. A skipped test case exits with
// test::skip_exit_code, which tests/CMakeLists.txt gives CTest as SKIP_RETURN_CODE, so a missing tool
// or missing ../shared shows as "Skipped" in ctest, never as "Passed".
//
// Catch2's implementation is not compiled here: it comes compiled from Debian's catch2 package
// (libCatch2WithMain.a), whose main, renamed promanim_catch2_main by tests/CMakeLists.txt, runs the
// session; the main below runs it and then reports the skips. Compiling the implementation here
// (CATCH_CONFIG_RUNNER) cost about 14 CPU seconds in each build of scripts/test.sh.
#define CATCH_CONFIG_EXTERNAL_INTERFACES
#include <catch2/catch.hpp>

#include <cstdio>

#include "test_support.hpp"

namespace {

// Counts the assertions of the running test case, so a skip that comes after an assertion (which
// would report a half-run test as skipped) fails the test instead.
struct SkipGuard : Catch::TestEventListenerBase {
    using TestEventListenerBase::TestEventListenerBase;
    void testCaseStarting(Catch::TestCaseInfo const& info) override {
        promanim::test::detail::begin_test_case(info.name);
    }
    bool assertionEnded(Catch::AssertionStats const& stats) override {
        (void)stats;
        promanim::test::detail::count_assertion();
        return true;
    }
};
CATCH_REGISTER_LISTENER(SkipGuard)

}  // namespace

// libCatch2WithMain.a's `int main(int argc, char* argv[]) { return Catch::Session().run(argc, argv); }`.
extern "C" int promanim_catch2_main(int argc, char* argv[]);

int main(int argc, char* argv[]) {
    const int result = promanim_catch2_main(argc, argv);
    if (result != 0) return result;
    // Every test case that ran was skipped (the normal case under CTest, which runs one per process):
    // report the skip. A run of many cases where only some skipped passes, and lists them.
    const auto& counts = promanim::test::detail::skip_counts();
    if (counts.cases_run > 0 && counts.cases_skipped == counts.cases_run) return promanim::test::skip_exit_code;
    if (counts.cases_skipped > 0)
        std::printf("%d of %d test cases were skipped (see SKIPPED lines above)\n", counts.cases_skipped, counts.cases_run);
    return 0;
}
