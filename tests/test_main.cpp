// Catch2's runner for every stage's tests (one test file per stage, tagged by stage).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
