// This process's memory from /proc/self/status (Linux), for rigd's --stats, rigmap's summary
// and rigmap_bench. VmHWM, not getrusage's ru_maxrss: the latter survives execve, so a program
// started through vfork (posix_spawn) by a big process would report its parent's peak.
#pragma once

namespace tumble::io {

// The value of `key` ("VmHWM", "VmRSS") in kB; -1 when /proc is not there or lacks the key.
long proc_status_kib(const char* key);

inline long peak_rss_kib() { return proc_status_kib("VmHWM"); }

}  // namespace tumble::io
