// The batch CLI; everything lives in cli/ so that tests can run it in-process.
#include <iostream>

#include "cli/cli.h"

int main(int argc, char** argv)
{
    return stsculpt::cli::run(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
