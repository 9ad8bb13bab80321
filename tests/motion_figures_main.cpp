// promanim-motion-figures OUT.glb TAGS.json SCHEDULE.json [NAME]: prints the motion figures of one
// animated output (tests/motion_figures.hpp); scripts/motion_figures.sh runs it for every humanoid.
#include <exception>
#include <iostream>

#include "motion_figures.hpp"

int main(int argc, char** argv) {
    if (argc < 4 || argc > 5) {
        std::cerr << "usage: promanim-motion-figures OUT.glb TAGS.json SCHEDULE.json [NAME]\n";
        return 2;
    }
    try {
        const auto f = promanim::test::measure_motion(argv[1], argv[2], argv[3]);
        std::cout << promanim::test::format_figures(argc == 5 ? argv[4] : argv[1], f);
    } catch (const std::exception& e) {
        std::cerr << argv[1] << ": " << e.what() << "\n";
        return 1;
    }
    return 0;
}
