// VN-100 ASCII commands and replies (docs/protocols/vn100.md §2.2): the manual's checksum vectors
// and errata, commands in both checksum modes, reply and $VNERR parsing, binary-output register
// round trips.
#include <gtest/gtest.h>

#include <string>
#include <string_view>

#include "vn100/crc16.hpp"
#include "vn100/vn_ascii.hpp"

namespace tumble::vn100 {
namespace {

std::span<const uint8_t> bytes_of(std::string_view s) {
    return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

SentenceStatus lex(std::string_view s, Sentence& out, size_t cap = kDefaultMaxSentenceBytes) {
    return lex_sentence(bytes_of(s), cap, out);
}

// The manual's vectors as verified in docs/protocols/vn100.md §2.2.
TEST(Vn100Ascii, ManualChecksumVectors) {
    EXPECT_EQ(read_register(5, ChecksumMode::kXor8).str(), "$VNRRG,5*46\r\n");
    EXPECT_EQ(write_baud_rate(9600, 0, ChecksumMode::kXor8).str(), "$VNWRG,5,9600*60\r\n");
    EXPECT_EQ(write_settings(ChecksumMode::kXor8).str(), "$VNWNV*57\r\n");
    EXPECT_EQ(restore_factory(ChecksumMode::kXor8).str(), "$VNRFS*5F\r\n");
    EXPECT_EQ(reset(ChecksumMode::kXor8).str(), "$VNRST*4D\r\n");
    for (const char* s : {"$VNRRG,5*46\r\n",
                          "$VNWRG,5,9600*60\r\n",
                          "$VNWNV*57\r\n",
                          "$VNRFS*5F\r\n",
                          "$VNRST*4D\r\n",
                          "$VNRRG,07,40*5C\r\n"}) {
        Sentence sen;
        ASSERT_EQ(lex(s, sen), SentenceStatus::kOk) << s;
        EXPECT_TRUE(sen.checksum_ok) << s;
        EXPECT_EQ(sen.kind, ChecksumKind::kXor8);
        EXPECT_EQ(sen.bytes, std::string_view(s).size());
    }
}

// Manual errata (docs/protocols/vn100.md §2.2): two printed checksums were computed over "RRG".
TEST(Vn100Ascii, ManualErrata) {
    Sentence s;
    ASSERT_EQ(lex("$VNWRG,05,115200*5D\r\n", s), SentenceStatus::kOk);
    EXPECT_FALSE(s.checksum_ok);
    ASSERT_EQ(lex("$VNWRG,05,115200*58\r\n", s), SentenceStatus::kOk);
    EXPECT_TRUE(s.checksum_ok);
    ASSERT_EQ(lex("$VNWRG,06,14*5C\r\n", s), SentenceStatus::kOk);
    EXPECT_FALSE(s.checksum_ok);
    ASSERT_EQ(lex("$VNWRG,06,14*59\r\n", s), SentenceStatus::kOk);
    EXPECT_TRUE(s.checksum_ok);
}

TEST(Vn100Ascii, RigBinaryOutputCommand) {
    // docs/protocols/vn100.md §2.2: Common TimeStartup + AngularRate; IMU UncompAccel + UncompGyro
    // + Accel + AngularRate + SensSat; 800/8 = 100 Hz on port 1.
    BinaryOutputConfig cfg;
    cfg.async_mode = 1;
    cfg.rate_divisor = 8;
    cfg.sel.add(kCommon, common::kTimeStartup | common::kAngularRate);
    cfg.sel.add(
        kImu,
        imu::kUncompAccel | imu::kUncompGyro | imu::kAccel | imu::kAngularRate | imu::kSensSat);
    EXPECT_EQ(write_binary_output(1, cfg, ChecksumMode::kXor8).str(),
              "$VNWRG,75,1,8,05,0021,0E0C*51\r\n");
    // Turning an output off (manual example).
    EXPECT_EQ(write_binary_output(1, BinaryOutputConfig{}, ChecksumMode::kXor8).str(),
              "$VNWRG,75,0,0,00*58\r\n");
    EXPECT_EQ(write_binary_output(0, cfg, ChecksumMode::kXor8).len, 0u);
    EXPECT_EQ(write_binary_output(4, cfg, ChecksumMode::kXor8).len, 0u);
}

TEST(Vn100Ascii, ParsesBinaryOutputReplies) {
    Sentence s;
    Reply r;
    int out = 0;
    BinaryOutputConfig cfg;
    // The manual's example with the checksum bypass.
    ASSERT_EQ(lex("$VNWRG,75,2,16,01,0029*XX\r\n", s), SentenceStatus::kOk);
    EXPECT_EQ(s.kind, ChecksumKind::kBypass);
    EXPECT_TRUE(s.checksum_ok);
    ASSERT_TRUE(parse_reply(s.body, r));
    EXPECT_EQ(r.command, "WRG");
    EXPECT_EQ(r.reg, 75);
    ASSERT_TRUE(parse_binary_output(r, out, cfg));
    EXPECT_EQ(out, 1);
    EXPECT_EQ(cfg.async_mode, 2);
    EXPECT_EQ(cfg.rate_divisor, 16);
    EXPECT_EQ(cfg.sel.groups, 0x01);
    EXPECT_EQ(cfg.sel.fields[kCommon], 0x0029);
    // The read reply of an output that is off.
    ASSERT_EQ(lex("$VNRRG,75,0,0,00*5D\r\n", s), SentenceStatus::kOk);
    EXPECT_TRUE(s.checksum_ok);
    ASSERT_TRUE(parse_reply(s.body, r));
    EXPECT_EQ(r.command, "RRG");
    ASSERT_TRUE(parse_binary_output(r, out, cfg));
    EXPECT_EQ(cfg, BinaryOutputConfig{});
    // Too few or too many field words for the group byte.
    ASSERT_TRUE(parse_reply("VNRRG,76,1,8,05,0021", r));
    EXPECT_FALSE(parse_binary_output(r, out, cfg));
    ASSERT_TRUE(parse_reply("VNRRG,76,1,8,01,0021,0001", r));
    EXPECT_FALSE(parse_binary_output(r, out, cfg));
    ASSERT_TRUE(parse_reply("VNRRG,5,9600", r));
    EXPECT_FALSE(parse_binary_output(r, out, cfg));  // not register 75-77
}

TEST(Vn100Ascii, CommandsRoundTripInBothModes) {
    BinaryOutputConfig cfg;
    cfg.async_mode = 3;
    cfg.rate_divisor = 2;
    cfg.sel.add(kCommon, 0x3F3D);
    cfg.sel.add(kImu, 0x1FFF);
    cfg.sel.add(kAttitude, 0x01FF);
    for (ChecksumMode mode : {ChecksumMode::kXor8, ChecksumMode::kCrc16}) {
        SCOPED_TRACE(mode == ChecksumMode::kXor8 ? "xor8" : "crc16");
        const Command cmds[] = {read_register(75, mode),
                                write_register(30, "0,0,0,0,3,0,1", mode),
                                write_settings(mode),
                                restore_factory(mode),
                                reset(mode),
                                async_output(false, mode),
                                async_output(true, mode),
                                write_baud_rate(921600, 2, mode),
                                write_ador(0, 0, mode),
                                write_adof(200, 1, mode),
                                write_binary_output(3, cfg, mode)};
        const char* bodies[] = {"VNRRG,75",
                                "VNWRG,30,0,0,0,0,3,0,1",
                                "VNWNV",
                                "VNRFS",
                                "VNRST",
                                "VNASY,0",
                                "VNASY,1",
                                "VNWRG,5,921600,2",
                                "VNWRG,6,0",
                                "VNWRG,7,200,1",
                                "VNWRG,77,3,2,15,3F3D,1FFF,01FF"};
        for (size_t i = 0; i < std::size(cmds); ++i) {
            Sentence s;
            ASSERT_EQ(lex(cmds[i].str(), s), SentenceStatus::kOk) << cmds[i].str();
            EXPECT_TRUE(s.checksum_ok);
            EXPECT_EQ(s.kind,
                      mode == ChecksumMode::kXor8 ? ChecksumKind::kXor8 : ChecksumKind::kCrc16);
            EXPECT_EQ(s.body, bodies[i]);
            EXPECT_EQ(s.bytes, cmds[i].len);
        }
        // The device echoes the write as its reply: parse it back to the same config.
        Sentence s;
        ASSERT_EQ(lex(cmds[10].str(), s), SentenceStatus::kOk);
        Reply r;
        ASSERT_TRUE(parse_reply(s.body, r));
        int out = 0;
        BinaryOutputConfig back;
        ASSERT_TRUE(parse_binary_output(r, out, back));
        EXPECT_EQ(out, 3);
        EXPECT_EQ(back, cfg);
    }
    // CRC mode: 4 upper-case hex digits of the CRC over the body.
    const Command c = read_register(5, ChecksumMode::kCrc16);
    char expect[16];
    std::snprintf(expect, sizeof expect, "%04X", unsigned{crc16(bytes_of("VNRRG,5"))});
    EXPECT_EQ(c.str(), std::string("$VNRRG,5*") + expect + "\r\n");
}

TEST(Vn100Ascii, ErrorReplies) {
    for (int code : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 255}) {
        const std::string body = "VNERR," + std::to_string(code);
        const Command c = make_command(body, ChecksumMode::kXor8);
        Sentence s;
        ASSERT_EQ(lex(c.str(), s), SentenceStatus::kOk);
        Reply r;
        ASSERT_TRUE(parse_reply(s.body, r));
        EXPECT_TRUE(r.is_error());
        EXPECT_EQ(r.error_code, code);
        EXPECT_NE(error_name(code), nullptr) << code;
    }
    EXPECT_STREQ(error_name(3), "invalid checksum");
    EXPECT_STREQ(error_name(12), "insufficient baud rate");
    EXPECT_EQ(error_name(13), nullptr);
    EXPECT_EQ(error_name(0), nullptr);
    Reply r;
    EXPECT_FALSE(parse_reply("VNERR", r));
    EXPECT_FALSE(parse_reply("VNERR,x", r));
    EXPECT_FALSE(parse_reply("VNERR,3,4", r));
}

TEST(Vn100Ascii, RepliesOfOtherTalkers) {
    Reply r;
    ASSERT_TRUE(parse_reply("GPRMC,000012.800,V,,,,,0.00,0.00,060180,,,N", r));
    EXPECT_EQ(r.talker, "GP");
    EXPECT_EQ(r.command, "RMC");
    EXPECT_EQ(r.reg, -1);
    EXPECT_FALSE(r.is_error());
    ASSERT_EQ(r.n_params, 12u);
    EXPECT_EQ(r.params[0], "000012.800");
    EXPECT_EQ(r.params[2], "");
    ASSERT_TRUE(parse_reply("VNYMR,+1.0,-2.0", r));
    EXPECT_EQ(r.command, "YMR");
    EXPECT_EQ(r.n_params, 2u);
    ASSERT_TRUE(parse_reply("VNRRG,07,40", r));
    EXPECT_EQ(r.reg, 7);
    ASSERT_EQ(r.n_params, 1u);
    EXPECT_EQ(r.params[0], "40");
    EXPECT_FALSE(parse_reply("VNRR", r));
    EXPECT_FALSE(parse_reply("VNRRG", r));      // RRG without a register
    EXPECT_FALSE(parse_reply("VNRRG,abc", r));  // register not a number
    EXPECT_FALSE(parse_reply("VNRRG,256", r));
    std::string many = "VNYMR";
    for (int i = 0; i < 33; ++i) many += ",1";
    EXPECT_FALSE(parse_reply(many, r));
}

TEST(Vn100Ascii, LexerRejections) {
    Sentence s;
    EXPECT_EQ(lex("", s), SentenceStatus::kNeedMore);
    EXPECT_EQ(lex("$VNRRG,5*4", s), SentenceStatus::kNeedMore);
    EXPECT_EQ(lex("$VNRRG,5*46\r", s), SentenceStatus::kNeedMore);
    EXPECT_EQ(lex("VNRRG,5*46\r\n", s), SentenceStatus::kBadStart);
    EXPECT_EQ(lex("$VNRRG,5*46\rX", s), SentenceStatus::kBadChar);
    EXPECT_EQ(lex("$VNRRG,5*46\n", s), SentenceStatus::kBadChar);
    EXPECT_EQ(lex("$VNR\xFARG,5*46\r\n", s), SentenceStatus::kBadChar);
    EXPECT_EQ(lex("$VNRRG,$VNRRG,5*46\r\n", s), SentenceStatus::kBadChar);
    EXPECT_EQ(lex("$VNRRG,5\r\n", s), SentenceStatus::kNoChecksum);
    EXPECT_EQ(lex("$VNRRG,5*4\r\n", s), SentenceStatus::kNoChecksum);
    EXPECT_EQ(lex("$VNRRG,5*466\r\n", s), SentenceStatus::kNoChecksum);
    EXPECT_EQ(lex("$VNRRG,5*4G\r\n", s), SentenceStatus::kNoChecksum);
    EXPECT_EQ(lex("$VNRRG,5*46\r\n", s, 12), SentenceStatus::kTooLong);
    EXPECT_EQ(lex("$VNRRG,5*46\r\n", s, 13), SentenceStatus::kOk);
    ASSERT_EQ(lex("$vnrrg,5*46\r\n", s), SentenceStatus::kOk);
    EXPECT_FALSE(s.checksum_ok);  // case matters in the XOR
    ASSERT_EQ(lex("$VNRRG,1*XXXX\r\n", s), SentenceStatus::kOk);
    EXPECT_EQ(s.kind, ChecksumKind::kBypass);
    EXPECT_EQ(s.body, "VNRRG,1");
    // Lower-case hex digits are read too.
    const Command c = read_register(11, ChecksumMode::kXor8);  // "$VNRRG,11*73"
    EXPECT_EQ(c.str(), "$VNRRG,11*73\r\n");
    ASSERT_EQ(lex("$VNRRG,8*4b\r\n", s), SentenceStatus::kOk);
    EXPECT_TRUE(s.checksum_ok);
}

TEST(Vn100Ascii, CommandThatDoesNotFit) {
    const std::string big(300, 'A');
    EXPECT_EQ(write_register(30, big, ChecksumMode::kXor8).len, 0u);
    EXPECT_EQ(make_command(big, ChecksumMode::kCrc16).len, 0u);
}

}  // namespace
}  // namespace tumble::vn100
