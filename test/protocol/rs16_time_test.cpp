// Header time YMD <-> UTC ns (docs/protocols/rs16.md §1.1.1), checked against hand-computed
// instants and against libc timegm over a seeded sample.
#include <gtest/gtest.h>

#include <ctime>
#include <random>

#include "rs16/ymd_time.hpp"

namespace tumble::rs16 {
namespace {

constexpr int64_t kS = 1000000000;

YmdTime ymd(int y, int mo, int d, int h = 0, int mi = 0, int s = 0, int ms = 0, int us = 0) {
    YmdTime t;
    t.year_since_2000 = static_cast<uint8_t>(y - 2000);
    t.month = static_cast<uint8_t>(mo);
    t.day = static_cast<uint8_t>(d);
    t.hour = static_cast<uint8_t>(h);
    t.minute = static_cast<uint8_t>(mi);
    t.second = static_cast<uint8_t>(s);
    t.millisecond = static_cast<uint16_t>(ms);
    t.microsecond = static_cast<uint16_t>(us);
    return t;
}

TEST(Rs16Time, KnownInstants) {
    EXPECT_EQ(*ymd_to_utc_ns(ymd(2000, 1, 1)), 946684800 * kS);
    // 2024-03-01T00:00:00Z = 1709251200; one µs before it is the end of a leap February.
    EXPECT_EQ(*ymd_to_utc_ns(ymd(2024, 2, 29, 23, 59, 59, 999, 999)), 1709251200 * kS - 1000);
    EXPECT_EQ(*ymd_to_utc_ns(ymd(2024, 3, 1)), 1709251200 * kS);
    EXPECT_EQ(*ymd_to_utc_ns(ymd(2023, 12, 31, 23, 59, 59)), 1704067199 * kS);
    EXPECT_EQ(*ymd_to_utc_ns(ymd(2000, 2, 29)), 951782400 * kS);  // 2000 is a leap year
}

TEST(Rs16Time, InvalidFieldsAreRejected) {
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2023, 2, 29)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2100, 2, 29)));  // century, not a leap year
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 4, 31)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 0, 1)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 13, 1)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 1, 0)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 1, 1, 24)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 1, 1, 0, 60)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 1, 1, 0, 0, 0, 1000)));
    EXPECT_FALSE(ymd_to_utc_ns(ymd(2024, 1, 1, 0, 0, 0, 0, 1000)));
    EXPECT_FALSE(utc_ns_to_ymd(946684800 * kS - 1));
    EXPECT_FALSE(utc_ns_to_ymd(*ymd_to_utc_ns(ymd(2255, 12, 31, 23, 59, 59, 999, 999)) + 1000));
}

TEST(Rs16Time, EndOfMonthAndLeapYearRoundTrip) {
    for (int y : {2000, 2023, 2024, 2100, 2255}) {
        for (int mo = 1; mo <= 12; ++mo) {
            const int last = static_cast<int>(days_in_month(y, static_cast<unsigned>(mo)));
            for (int d : {1, last}) {
                const YmdTime t = ymd(y, mo, d, 23, 59, 59, 999, 999);
                const auto ns = ymd_to_utc_ns(t);
                ASSERT_TRUE(ns) << y << "-" << mo << "-" << d;
                const auto back = utc_ns_to_ymd(*ns);
                ASSERT_TRUE(back);
                EXPECT_EQ(*ymd_to_utc_ns(*back), *ns);
                EXPECT_EQ(back->day, d);
                EXPECT_EQ(back->month, mo);
                // One µs later is the next day's midnight.
                const auto next = utc_ns_to_ymd(*ns + 1000);
                if (next) {
                    EXPECT_EQ(next->hour, 0);
                    EXPECT_EQ(next->day, d == last ? 1 : d + 1);
                }
            }
        }
    }
    EXPECT_EQ(days_in_month(2024, 2), 29u);
    EXPECT_EQ(days_in_month(2100, 2), 28u);
    EXPECT_EQ(days_in_month(2000, 2), 29u);
}

TEST(Rs16Time, MatchesTimegmOnSeededSample) {
    std::mt19937 rng(20240301);
    std::uniform_int_distribution<int> year(2000, 2255), month(1, 12), hour(0, 23), minsec(0, 59),
        sub(0, 999);
    for (int i = 0; i < 5000; ++i) {
        const int y = year(rng), mo = month(rng);
        std::uniform_int_distribution<int> day(
            1, static_cast<int>(days_in_month(y, static_cast<unsigned>(mo))));
        const YmdTime t =
            ymd(y, mo, day(rng), hour(rng), minsec(rng), minsec(rng), sub(rng), sub(rng));
        std::tm tm{};
        tm.tm_year = y - 1900;
        tm.tm_mon = mo - 1;
        tm.tm_mday = t.day;
        tm.tm_hour = t.hour;
        tm.tm_min = t.minute;
        tm.tm_sec = t.second;
        const int64_t expect_s = static_cast<int64_t>(timegm(&tm));
        const auto ns = ymd_to_utc_ns(t);
        ASSERT_TRUE(ns);
        EXPECT_EQ(*ns, expect_s * kS + t.millisecond * 1000000LL + t.microsecond * 1000LL);
        const auto back = utc_ns_to_ymd(*ns);
        ASSERT_TRUE(back);
        EXPECT_EQ(*ymd_to_utc_ns(*back), *ns);
    }
}

TEST(Rs16Time, WireBytes) {
    uint8_t b[10] = {};
    store_ymd(b, ymd(2019, 7, 15, 10, 23, 0, 517, 42));
    const uint8_t expect[10] = {19, 7, 15, 10, 23, 0, 0x02, 0x05, 0x00, 0x2A};
    for (int i = 0; i < 10; ++i) EXPECT_EQ(b[i], expect[i]) << i;
    const YmdTime t = load_ymd(b);
    EXPECT_EQ(t.millisecond, 517);
    EXPECT_EQ(t.microsecond, 42);
}

}  // namespace
}  // namespace tumble::rs16
