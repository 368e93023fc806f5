#include "app/Commands.h"

int main(int argc, char** argv) {
    return pcvr::app::run(argc, argv);
}
