#include "app/Commands.h"

#include <fcntl.h>
#include <unistd.h>

int main(int argc, char** argv) {
    // Standard streams closed by whoever started pcvr would hand descriptors 0-2 to the next
    // files opened (and a runtime that closes descriptor 0, as Monado does, would close one of
    // those): /dev/null takes their places.
    int fd = ::open("/dev/null", O_RDWR);
    while (fd >= 0 && fd <= 2) fd = ::open("/dev/null", O_RDWR);
    if (fd > 2) ::close(fd);
    return pcvr::app::run(argc, argv);
}
