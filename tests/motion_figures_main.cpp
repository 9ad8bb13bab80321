// promanim-motion-figures OUT.glb TAGS.json SCHEDULE.json [NAME] [--apexes]: prints the motion figures
// of one animated output (tests/motion_figures.hpp); scripts/motion_figures.sh runs it for every
// humanoid. --apexes adds a line per head gesture (its apex and the nearest level-3 peak).
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "motion_figures.hpp"

int main(int argc, char** argv) {
    std::vector<std::string> args;
    bool apexes = false;
    for (int i = 1; i < argc; ++i) {
        if (std::string(argv[i]) == "--apexes") apexes = true;
        else args.emplace_back(argv[i]);
    }
    if (args.size() < 3 || args.size() > 4) {
        std::cerr << "usage: promanim-motion-figures OUT.glb TAGS.json SCHEDULE.json [NAME] [--apexes]\n";
        return 2;
    }
    try {
        const auto f = promanim::test::measure_motion(args[0], args[1], args[2]);
        std::cout << promanim::test::format_figures(args.size() == 4 ? args[3] : args[0], f);
        if (apexes) std::cout << promanim::test::format_head_apexes(f);
    } catch (const std::exception& e) {
        std::cerr << args[0] << ": " << e.what() << "\n";
        return 1;
    }
    return 0;
}
