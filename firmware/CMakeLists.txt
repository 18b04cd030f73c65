# rigd and its drivers: common + LCM + POSIX only, so it cross-builds for arm64.
