// The 10-byte YMD timestamp of the MSOP header, DIFOP and UCWP (docs/protocols/rs16.md §1.1.1),
// converted as UTC (timegm-style, never local time: the manual calls the field UTC, §1.1.1).
#pragma once

#include <cstdint>
#include <optional>

namespace tumble::rs16 {

struct YmdTime {
    uint8_t year_since_2000 = 0;  // 0..255 -> 2000..2255
    uint8_t month = 1;            // 1..12
    uint8_t day = 1;              // 1..31
    uint8_t hour = 0;
    uint8_t minute = 0;
    uint8_t second = 0;        // 0..60 (60: a leap second, counted as timegm does)
    uint16_t millisecond = 0;  // 0..999
    uint16_t microsecond = 0;  // 0..999
};

inline constexpr int64_t kYmdMinUtcNs = 946684800LL * 1000000000LL;  // 2000-01-01T00:00:00Z

YmdTime load_ymd(const uint8_t* p);
void store_ymd(uint8_t* p, const YmdTime& t);

// Days from 1970-01-01 to the civil date (proleptic Gregorian); valid for years >= 1970.
int64_t days_since_epoch(int year, unsigned month, unsigned day);
unsigned days_in_month(int year, unsigned month);

// nullopt when a field is out of range (month 0, day 31 in April, ms 1000, ...).
std::optional<int64_t> ymd_to_utc_ns(const YmdTime& t);
// The inverse, truncating below 1 µs; nullopt outside 2000..2255.
std::optional<YmdTime> utc_ns_to_ymd(int64_t utc_ns);

// True when all ten bytes are zero (a UCWP without a time, a unit that never had one set).
bool ymd_is_zero(const YmdTime& t);

}  // namespace tumble::rs16
