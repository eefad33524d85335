// Runner of the native tests. `--vectors=PATH` names protocol/vectors.txt (default
// ../protocol/vectors.txt, relative to arduino_firmware/, where `pio test` and the Makefile run).
// The suite is built once per variant of the firmware (config.h UGV_SIDE_RANGERS); it says
// which it is first.
#define DOCTEST_CONFIG_IMPLEMENT
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "doctest_include.h"
#include "protocol.h"
#include "ranger_logic.h"
#include "support.h"

std::string g_vectors_path = "../protocol/vectors.txt";

int main(int argc, char** argv) {
    std::vector<char*> rest;
    for (int i = 0; i < argc; ++i) {
        if (std::strncmp(argv[i], "--vectors=", 10) == 0) g_vectors_path = argv[i] + 10;
        else rest.push_back(argv[i]);
    }
    std::printf("native tests: %u rangers, message set %04X\n", unsigned(rangers::COUNT),
                unsigned(proto::MESSAGE_SET_HASH));
    doctest::Context context;
#ifdef PIO_UNIT_TESTING
    context.setOption("success", true);      // PlatformIO reads every case's outcome
    context.setOption("no-exitcode", true);
#endif
    context.applyCommandLine(static_cast<int>(rest.size()), rest.data());
    return context.run();
}
