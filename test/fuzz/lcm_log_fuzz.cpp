// libFuzzer target: the LCM log reader (io/lcm_log.hpp) over any bytes, each IMU message it
// returns checked against its frame (lcm/imu_integrity.hpp). Checks the reader's bookkeeping:
// events come in file order, each lies inside the file, and the bytes it read and skipped never
// exceed the file. Seeds (corpus/lcm_log/), cut at event boundaries from
// test/data/lcm/schema1_tigs_seed4.lcm (its README says where that log comes from): its first
// 6 events, 3 events from its first MTi-30 sample on, and its first 3 events with 100 bytes of
// the 4th (a cut log).
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "io/lcm_log.hpp"
#include "lcm/decode.hpp"
#include "lcm/imu_integrity.hpp"
#include "rig/imu_sample_t.hpp"

namespace {

void check(bool ok) {
    if (!ok) std::abort();
}

// The input as a file the reader can open (a memfd: no disk, one per process).
std::string as_file(const uint8_t* data, size_t size) {
    static const int fd = memfd_create("lcm_log_fuzz", 0);
    check(fd >= 0);
    check(ftruncate(fd, 0) == 0);
    size_t done = 0;
    while (done < size) {
        const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
        check(n > 0);
        done += static_cast<size_t>(n);
    }
    return "/proc/self/fd/" + std::to_string(fd);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    tumble::io::LogReader r;
    check(r.open(as_file(data, size)));
    check(r.bytes() == size);
    tumble::io::LogEvent e;
    uint64_t last_end = 0, read_bytes = 0;
    while (r.next(e)) {
        const uint64_t end = e.offset + 28 + e.channel.size() + e.data.size();
        check(e.offset >= last_end && end <= size);
        last_end = end;
        read_bytes += end - e.offset;
        if (e.channel.rfind("IMU_", 0) == 0) {
            rig::imu_sample_t m{};
            if (tumble::lcmmsg::decode_exact(std::span<const uint8_t>(e.data), m))
                (void)tumble::lcmmsg::check_imu_raw(m);
        }
    }
    check(read_bytes + r.skipped_bytes() <= size);
    return 0;
}
