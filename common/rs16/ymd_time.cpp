#include "rs16/ymd_time.hpp"

#include "util/bytes.hpp"

namespace tumble::rs16 {
namespace {

constexpr int64_t kNsPerS = 1000000000;
constexpr int64_t kSecondsPerDay = 86400;

bool is_leap(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

// Leap years in [1, year): the Gregorian rule counted in closed form.
int64_t leaps_before(int year) {
    const int64_t y = year - 1;
    return y / 4 - y / 100 + y / 400;
}

}  // namespace

YmdTime load_ymd(const uint8_t* p) {
    YmdTime t;
    t.year_since_2000 = p[0];
    t.month = p[1];
    t.day = p[2];
    t.hour = p[3];
    t.minute = p[4];
    t.second = p[5];
    t.millisecond = load_be16(p + 6);
    t.microsecond = load_be16(p + 8);
    return t;
}

void store_ymd(uint8_t* p, const YmdTime& t) {
    p[0] = t.year_since_2000;
    p[1] = t.month;
    p[2] = t.day;
    p[3] = t.hour;
    p[4] = t.minute;
    p[5] = t.second;
    store_be16(p + 6, t.millisecond);
    store_be16(p + 8, t.microsecond);
}

unsigned days_in_month(int year, unsigned month) {
    static constexpr unsigned kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    if (month < 1 || month > 12) return 0;
    return month == 2 && is_leap(year) ? 29u : kDays[month - 1];
}

int64_t days_since_epoch(int year, unsigned month, unsigned day) {
    int64_t days = 365 * int64_t{year - 1970} + (leaps_before(year) - leaps_before(1970));
    for (unsigned m = 1; m < month; ++m) days += days_in_month(year, m);
    return days + int64_t{day} - 1;
}

std::optional<int64_t> ymd_to_utc_ns(const YmdTime& t) {
    const int year = 2000 + t.year_since_2000;
    if (t.month < 1 || t.month > 12) return std::nullopt;
    if (t.day < 1 || t.day > days_in_month(year, t.month)) return std::nullopt;
    if (t.hour > 23 || t.minute > 59 || t.second > 60) return std::nullopt;
    if (t.millisecond > 999 || t.microsecond > 999) return std::nullopt;
    const int64_t s = days_since_epoch(year, t.month, t.day) * kSecondsPerDay +
                      int64_t{t.hour} * 3600 + int64_t{t.minute} * 60 + int64_t{t.second};
    return s * kNsPerS + int64_t{t.millisecond} * 1000000 + int64_t{t.microsecond} * 1000;
}

std::optional<YmdTime> utc_ns_to_ymd(int64_t utc_ns) {
    if (utc_ns < kYmdMinUtcNs) return std::nullopt;
    const int64_t s = utc_ns / kNsPerS;
    const int64_t sub_us = (utc_ns % kNsPerS) / 1000;
    int64_t days = s / kSecondsPerDay;
    const int64_t sod = s % kSecondsPerDay;
    int year = 2000;
    // At most 256 iterations: the field only spans 2000..2255.
    for (;; ++year) {
        const int64_t in_year = is_leap(year) ? 366 : 365;
        const int64_t start = days_since_epoch(year, 1, 1);
        if (days < start + in_year) {
            days -= start;
            break;
        }
        if (year >= 2255) return std::nullopt;
    }
    unsigned month = 1;
    while (days >= days_in_month(year, month)) days -= days_in_month(year, month++);
    YmdTime t;
    t.year_since_2000 = static_cast<uint8_t>(year - 2000);
    t.month = static_cast<uint8_t>(month);
    t.day = static_cast<uint8_t>(days + 1);
    t.hour = static_cast<uint8_t>(sod / 3600);
    t.minute = static_cast<uint8_t>(sod / 60 % 60);
    t.second = static_cast<uint8_t>(sod % 60);
    t.millisecond = static_cast<uint16_t>(sub_us / 1000);
    t.microsecond = static_cast<uint16_t>(sub_us % 1000);
    return t;
}

bool ymd_is_zero(const YmdTime& t) {
    return t.year_since_2000 == 0 && t.month == 0 && t.day == 0 && t.hour == 0 && t.minute == 0 &&
           t.second == 0 && t.millisecond == 0 && t.microsecond == 0;
}

}  // namespace tumble::rs16
