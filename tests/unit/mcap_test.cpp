// MCAP writer and reader: round trip, the raw byte layout, and what broken or unfinished files
// read as.
#include "uav/mcap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace uav::mcap {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

const std::string kMagic("\x89MCAP0\r\n", 8);
const std::string kStateIdl =
    "module uav { module msgs {\n"
    "struct VehicleState { unsigned long long tick; double position[3]; };\n"
    "}; };\n";
const std::string kTargetIdl =
    "module uav { module msgs {\n"
    "struct TargetState { unsigned long long tick; double position[3]; double heading; };\n"
    "}; };\n";

// A fresh file path per test, removed afterwards.
class McapFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("mcap_test_" + std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::uint64_t le(const Bytes& b, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(b.at(at + i)) << (8 * i);
  return v;
}

void put_le(Bytes& b, std::size_t at, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.at(at + i) = static_cast<std::uint8_t>(v >> (8 * i));
}

// A CDR-looking payload whose bytes depend on i, so read-back can be checked.
Bytes payload(std::uint32_t i) {
  Bytes b = {0x00, 0x01, 0x00, 0x00};
  for (int k = 0; k < 8 + static_cast<int>(i % 5); ++k)
    b.push_back(static_cast<std::uint8_t>(i + k));
  return b;
}

struct Written {
  std::map<std::uint16_t, std::uint64_t> counts;
  std::vector<Message> messages;  // data pointers unused
  std::vector<Bytes> payloads;
};

// Two schemas, three channels, `n` messages round-robin with log times 1 ms apart.
Written write_run(Writer& w, std::uint32_t n, std::uint64_t t0 = 1'000'000'000) {
  const auto state = w.add_schema("uav::msgs::VehicleState", "omgidl", kStateIdl);
  const auto target = w.add_schema("uav::msgs::TargetState", "omgidl", kTargetIdl);
  const std::uint16_t channels[] = {
      w.add_channel(state, "uav/vehicle/state", "cdr", {{"qos", "reliable"}}),
      w.add_channel(target, "uav/target/state", "cdr"),
      w.add_channel(state, "uav/vehicle/estimate", "cdr")};
  Written out;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Bytes p = payload(i);
    Message m;
    m.channel_id = channels[i % 3];
    m.sequence = i / 3;
    m.log_time_ns = t0 + 1'000'000ull * i;
    m.publish_time_ns = m.log_time_ns - 500;
    w.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, p.data(), p.size());
    ++out.counts[m.channel_id];
    out.messages.push_back(m);
    out.payloads.push_back(p);
  }
  return out;
}

TEST(Crc32, MatchesTheStandardCheckValueAndChains) {
  const std::string s = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32(p, s.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(p + 4, 5, crc32(p, 4)), 0xCBF43926u);
}

TEST_F(McapFile, RoundTripKeepsSchemasChannelsCountsAndTimes) {
  // GIVEN 2 schemas, 3 channels and 300 messages with increasing log times
  Written in;
  {
    Writer w(path("run.mcap"), "x-uav");
    in = write_run(w, 300);
    w.close();
  }
  // WHEN the file is read back
  const Summary s = read_summary(path("run.mcap"));
  // THEN everything written is there and every check passed
  EXPECT_EQ(s.profile, "x-uav");
  EXPECT_FALSE(s.library.empty());
  ASSERT_EQ(s.schemas.size(), 2u);
  EXPECT_EQ(s.schemas.at(1).name, "uav::msgs::VehicleState");
  EXPECT_EQ(s.schemas.at(1).encoding, "omgidl");
  EXPECT_EQ(s.schemas.at(1).data, kStateIdl);
  EXPECT_EQ(s.schemas.at(2).name, "uav::msgs::TargetState");
  EXPECT_EQ(s.schemas.at(2).data, kTargetIdl);
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.channels.at(1).topic, "uav/vehicle/state");
  EXPECT_EQ(s.channels.at(1).message_encoding, "cdr");
  EXPECT_EQ(s.channels.at(1).metadata.at("qos"), "reliable");
  EXPECT_EQ(s.channels.at(2).schema_id, 2);
  EXPECT_EQ(s.channels.at(3).schema_id, 1);
  EXPECT_EQ(s.message_count, in.counts);
  EXPECT_EQ(s.message_count.at(1), 100u);
  EXPECT_EQ(s.messages, 300u);
  EXPECT_EQ(s.first_log_time, 1'000'000'000u);
  EXPECT_EQ(s.last_log_time, 1'000'000'000u + 299u * 1'000'000u);
  EXPECT_TRUE(s.log_times_monotonic) << s.non_monotonic;
  EXPECT_TRUE(s.has_data_end);
  EXPECT_TRUE(s.has_footer);
  EXPECT_TRUE(s.statistics_match);
  EXPECT_TRUE(s.data_crc_verified);
  EXPECT_TRUE(s.summary_crc_verified);
}

TEST_F(McapFile, MessagesReadBackInFileOrderWithTheirBytes) {
  Written in;
  {
    Writer w(path("run.mcap"));
    in = write_run(w, 250);
  }  // closed by the destructor
  std::size_t i = 0;
  read_messages(path("run.mcap"), [&](const Message& m) {
    ASSERT_LT(i, in.messages.size());
    EXPECT_EQ(m.channel_id, in.messages[i].channel_id);
    EXPECT_EQ(m.sequence, in.messages[i].sequence);
    EXPECT_EQ(m.log_time_ns, in.messages[i].log_time_ns);
    EXPECT_EQ(m.publish_time_ns, in.messages[i].publish_time_ns);
    EXPECT_EQ(Bytes(m.data, m.data + m.size), in.payloads[i]);
    ++i;
  });
  EXPECT_EQ(i, in.messages.size());
}

TEST_F(McapFile, RawBytesFollowTheSpecLayout) {
  {
    Writer w(path("run.mcap"), "x-uav");
    write_run(w, 30);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  ASSERT_GT(b.size(), 2 * kMagic.size() + 29);
  // Both ends carry the magic.
  EXPECT_EQ(std::string(b.begin(), b.begin() + 8), kMagic);
  EXPECT_EQ(std::string(b.end() - 8, b.end()), kMagic);
  // The first record is a Header: opcode 0x01, u64 length, profile and library strings.
  EXPECT_EQ(b[8], 0x01);
  const std::uint64_t header_len = le(b, 9, 8);
  ASSERT_EQ(le(b, 17, 4), 5u);
  EXPECT_EQ(std::string(b.begin() + 21, b.begin() + 26), "x-uav");
  const std::uint64_t library_len = le(b, 26, 4);
  EXPECT_EQ(header_len, 4 + 5 + 4 + library_len);
  // Then the first Schema record.
  EXPECT_EQ(b[17 + header_len], 0x03);
  // The Footer: opcode 0x02, length 20, right before the closing magic.
  const std::size_t footer = b.size() - 8 - 29;
  ASSERT_EQ(b[footer], 0x02);
  ASSERT_EQ(le(b, footer + 1, 8), 20u);
  const std::uint64_t summary_start = le(b, footer + 9, 8);
  const std::uint64_t summary_offset_start = le(b, footer + 17, 8);
  const std::uint32_t summary_crc = static_cast<std::uint32_t>(le(b, footer + 25, 4));
  ASSERT_LT(summary_start, summary_offset_start);
  ASSERT_LT(summary_offset_start, footer);
  // summary_start points at a Schema record, directly after the DataEnd record (0x0F, length 4).
  EXPECT_EQ(b[summary_start], 0x03);
  EXPECT_EQ(b[summary_start - 13], 0x0F);
  EXPECT_EQ(le(b, summary_start - 12, 8), 4u);
  // The data CRC covers every byte before DataEnd; the summary CRC covers summary_start up to
  // the footer's CRC field.
  EXPECT_EQ(le(b, summary_start - 4, 4), crc32(b.data(), summary_start - 13));
  EXPECT_EQ(summary_crc, crc32(b.data() + summary_start, footer + 25 - summary_start));
  // Summary offsets: Schema, Channel, Statistics groups, each pointing at its records.
  std::vector<std::uint8_t> groups;
  for (std::size_t at = summary_offset_start; at < footer; at += 9 + 17) {
    ASSERT_EQ(b[at], 0x0E);
    ASSERT_EQ(le(b, at + 1, 8), 17u);
    const std::uint8_t op = b[at + 9];
    const std::uint64_t start = le(b, at + 10, 8);
    const std::uint64_t length = le(b, at + 18, 8);
    EXPECT_EQ(b.at(start), op);
    EXPECT_GT(length, 0u);
    groups.push_back(op);
  }
  EXPECT_EQ(groups, (std::vector<std::uint8_t>{0x03, 0x04, 0x0B}));
}

TEST_F(McapFile, RawRecordFieldsFollowTheSpecLayout) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 30);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  // Walk the records by their lengths alone, without the library's reader.
  std::map<std::uint8_t, std::vector<std::size_t>> at;  // opcode -> content offsets
  std::size_t pos = 8;
  while (pos + 9 <= b.size() - 8) {
    at[b[pos]].push_back(pos + 9);
    pos += 9 + le(b, pos + 1, 8);
  }
  ASSERT_EQ(pos, b.size() - 8);  // the lengths tile the file exactly up to the closing magic
  EXPECT_EQ(at[0x05].size(), 30u);
  EXPECT_EQ(at[0x03].size(), 4u);  // 2 in the data section, repeated in the summary
  EXPECT_EQ(at[0x04].size(), 6u);
  EXPECT_EQ(at[0x0F].size(), 1u);
  EXPECT_EQ(at[0x0B].size(), 1u);
  EXPECT_EQ(at[0x0E].size(), 3u);
  EXPECT_EQ(at[0x02].size(), 1u);

  // Schema: id u16, name, encoding, data as u32 length + bytes.
  std::size_t c = at[0x03][0];
  EXPECT_EQ(le(b, c, 2), 1u);
  const std::string name = "uav::msgs::VehicleState";
  ASSERT_EQ(le(b, c + 2, 4), name.size());
  EXPECT_EQ(std::string(b.begin() + c + 6, b.begin() + c + 6 + name.size()), name);
  c += 6 + name.size();
  ASSERT_EQ(le(b, c, 4), 6u);
  EXPECT_EQ(std::string(b.begin() + c + 4, b.begin() + c + 10), "omgidl");
  ASSERT_EQ(le(b, c + 10, 4), kStateIdl.size());
  EXPECT_EQ(std::string(b.begin() + c + 14, b.begin() + c + 14 + kStateIdl.size()), kStateIdl);

  // Channel: id u16, schema_id u16, topic, message_encoding, metadata map (u32 byte length).
  c = at[0x04][0];
  EXPECT_EQ(le(b, c, 2), 1u);
  EXPECT_EQ(le(b, c + 2, 2), 1u);
  const std::string topic = "uav/vehicle/state";
  ASSERT_EQ(le(b, c + 4, 4), topic.size());
  c += 8 + topic.size();
  ASSERT_EQ(le(b, c, 4), 3u);
  EXPECT_EQ(std::string(b.begin() + c + 4, b.begin() + c + 7), "cdr");
  c += 7;
  EXPECT_EQ(le(b, c, 4), 4u + 3u + 4u + 8u);  // {"qos": "reliable"}
  EXPECT_EQ(le(b, c + 4, 4), 3u);
  EXPECT_EQ(std::string(b.begin() + c + 8, b.begin() + c + 11), "qos");

  // Message: channel_id u16, sequence u32, log_time u64, publish_time u64, then the data.
  c = at[0x05][4];  // message i = 4: channel 2, sequence 1
  EXPECT_EQ(le(b, c, 2), 2u);
  EXPECT_EQ(le(b, c + 2, 4), 1u);
  EXPECT_EQ(le(b, c + 6, 8), 1'000'000'000u + 4u * 1'000'000u);
  EXPECT_EQ(le(b, c + 14, 8), 1'000'000'000u + 4u * 1'000'000u - 500u);
  EXPECT_EQ(le(b, c - 8, 8), 22u + payload(4).size());
  EXPECT_EQ(Bytes(b.begin() + c + 22, b.begin() + c + 22 + payload(4).size()), payload(4));

  // Statistics: message_count u64, schema_count u16, channel_count u32, attachment, metadata
  // and chunk counts u32, start and end time u64, channel_message_counts map<u16, u64>.
  c = at[0x0B][0];
  EXPECT_EQ(le(b, c, 8), 30u);
  EXPECT_EQ(le(b, c + 8, 2), 2u);
  EXPECT_EQ(le(b, c + 10, 4), 3u);
  EXPECT_EQ(le(b, c + 14, 4) + le(b, c + 18, 4) + le(b, c + 22, 4), 0u);
  EXPECT_EQ(le(b, c + 26, 8), 1'000'000'000u);
  EXPECT_EQ(le(b, c + 34, 8), 1'000'000'000u + 29u * 1'000'000u);
  ASSERT_EQ(le(b, c + 42, 4), 3u * 10u);
  EXPECT_EQ(le(b, c + 46, 2), 1u);
  EXPECT_EQ(le(b, c + 48, 8), 10u);
}

TEST_F(McapFile, TruncatedFileIsMalformed) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 300);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  // Cut in the middle (inside a Message record), inside the Footer, and inside the last magic.
  for (const std::size_t keep : {b.size() / 2, b.size() - 8 - 10, b.size() - 3}) {
    write_bytes(path("cut.mcap"), Bytes(b.begin(), b.begin() + keep));
    try {
      read_summary(path("cut.mcap"));
      ADD_FAILURE() << "a file cut to " << keep << " of " << b.size() << " bytes was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("cut.mcap"), std::string::npos) << e.what();
    }
  }
  write_bytes(path("cut.mcap"), Bytes(b.begin(), b.begin() + b.size() / 2));
  EXPECT_THROW(
      {
        try {
          read_summary(path("cut.mcap"));
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
}

TEST_F(McapFile, FlushedButNotClosedFileReadsBackMessageByMessage) {
  // GIVEN a run interrupted after a flush: simulated by copying the file before close()
  Written in;
  {
    Writer w(path("run.mcap"));
    in = write_run(w, 200);
    w.flush();
    fs::copy_file(path("run.mcap"), path("interrupted.mcap"));
    const Bytes more = payload(7);
    w.write(1, 999, 5'000'000'000, 5'000'000'000, more.data(), more.size());
  }
  // WHEN it is read THEN it is reported unfinished, with the counts of its data section
  const Summary s = read_summary(path("interrupted.mcap"));
  EXPECT_FALSE(s.has_footer);
  EXPECT_FALSE(s.has_data_end);
  EXPECT_FALSE(s.statistics_match);
  EXPECT_EQ(s.messages, 200u);
  EXPECT_EQ(s.message_count, in.counts);
  EXPECT_EQ(s.schemas.size(), 2u);
  EXPECT_EQ(s.channels.size(), 3u);
  EXPECT_TRUE(s.log_times_monotonic);
  // AND every message comes back with its bytes
  std::size_t i = 0;
  read_messages(path("interrupted.mcap"), [&](const Message& m) {
    ASSERT_LT(i, in.payloads.size());
    EXPECT_EQ(m.log_time_ns, in.messages[i].log_time_ns);
    EXPECT_EQ(Bytes(m.data, m.data + m.size), in.payloads[i]);
    ++i;
  });
  EXPECT_EQ(i, 200u);
  // AND the finished file has the extra message
  EXPECT_EQ(read_summary(path("run.mcap")).messages, 201u);
}

TEST_F(McapFile, WithoutFlushTheFileStillEndsOnARecordBoundary) {
  // GIVEN far more than one buffer of messages and no flush
  Writer w(path("run.mcap"));
  const Bytes big(1000, 0xAB);
  w.add_schema("uav::msgs::Blob", "omgidl", "struct Blob { sequence<octet> data; };");
  const auto ch = w.add_channel(1, "blob", "cdr");
  for (std::uint32_t i = 0; i < 500; ++i) w.write(ch, i, i, i, big.data(), big.size());
  // WHEN a copy is taken as if the process had died here
  fs::copy_file(path("run.mcap"), path("killed.mcap"));
  // THEN it reads as unfinished, holding some but not necessarily all messages
  const Summary s = read_summary(path("killed.mcap"));
  EXPECT_FALSE(s.has_footer);
  EXPECT_GT(s.messages, 0u);
  EXPECT_LE(s.messages, 500u);
  w.close();
  EXPECT_EQ(read_summary(path("run.mcap")).messages, 500u);
}

TEST_F(McapFile, NonMonotonicLogTimesAreDetectedPerChannel) {
  const Bytes p = payload(1);
  {
    // Channels interleave out of global order, but each channel alone only moves forward.
    Writer w(path("interleaved.mcap"));
    const auto a = w.add_channel(0, "a", "cdr");
    const auto b = w.add_channel(0, "b", "cdr");
    w.write(a, 0, 100, 100, p.data(), p.size());
    w.write(b, 0, 50, 50, p.data(), p.size());
    w.write(a, 1, 100, 100, p.data(), p.size());  // equal times are fine
    w.write(b, 1, 150, 150, p.data(), p.size());
  }
  const Summary ok = read_summary(path("interleaved.mcap"));
  EXPECT_TRUE(ok.log_times_monotonic) << ok.non_monotonic;
  EXPECT_EQ(ok.first_log_time, 50u);
  EXPECT_EQ(ok.last_log_time, 150u);
  EXPECT_TRUE(ok.statistics_match);
  {
    Writer w(path("backwards.mcap"));
    const auto a = w.add_channel(0, "a", "cdr");
    const auto b = w.add_channel(0, "b", "cdr");
    w.write(a, 0, 10, 10, p.data(), p.size());
    w.write(b, 0, 20, 20, p.data(), p.size());
    w.write(b, 1, 15, 15, p.data(), p.size());
    w.write(a, 1, 30, 30, p.data(), p.size());
  }
  const Summary bad = read_summary(path("backwards.mcap"));
  EXPECT_FALSE(bad.log_times_monotonic);
  EXPECT_NE(bad.non_monotonic.find("channel 2 (b)"), std::string::npos) << bad.non_monotonic;
  EXPECT_TRUE(bad.has_footer);  // legal MCAP, just not a recording we accept
}

// Hand-built files for what the Writer refuses to produce.
struct Raw {
  Bytes b{kMagic.begin(), kMagic.end()};
  std::size_t length_at = 0;
  void u8(std::uint8_t v) { b.push_back(v); }
  void uint(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void str(const std::string& s) {
    uint(s.size(), 4);
    b.insert(b.end(), s.begin(), s.end());
  }
  void begin(std::uint8_t op) {
    u8(op);
    length_at = b.size();
    uint(0, 8);
  }
  void end() { put_le(b, length_at, b.size() - length_at - 8, 8); }
  void header() {
    begin(0x01);
    str("");
    str("test");
    end();
  }
  void channel(std::uint16_t id, std::uint16_t schema_id, const std::string& topic = "t") {
    begin(0x04);
    uint(id, 2);
    uint(schema_id, 2);
    str(topic);
    str("cdr");
    uint(0, 4);
    end();
  }
  void message(std::uint16_t channel_id) {
    begin(0x05);
    uint(channel_id, 2);
    uint(0, 4);
    uint(1, 8);
    uint(1, 8);
    end();
  }
};

void expect_malformed(const std::string& path, const std::string& words) {
  try {
    read_summary(path);
    ADD_FAILURE() << path << " was accepted; expected an error about " << words;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST_F(McapFile, UnknownOrRedefinedIdsAreMalformed) {
  Raw m;
  m.header();
  m.channel(1, 0);
  m.message(2);
  write_bytes(path("channel.mcap"), m.b);
  expect_malformed(path("channel.mcap"), "unknown channel 2");

  Raw c;
  c.header();
  c.channel(1, 4);
  write_bytes(path("schema.mcap"), c.b);
  expect_malformed(path("schema.mcap"), "unknown schema 4");

  Raw h;
  h.channel(1, 0);
  write_bytes(path("noheader.mcap"), h.b);
  expect_malformed(path("noheader.mcap"), "not a Header");

  Raw r;
  r.header();
  r.channel(1, 0, "a");
  r.channel(1, 0, "a");  // a repeat is allowed, a different definition is not
  r.channel(1, 0, "b");
  write_bytes(path("redefined.mcap"), r.b);
  expect_malformed(path("redefined.mcap"), "Channel 1 redefined differently");

  // The same bytes with a valid start are an unfinished but readable file.
  Raw ok;
  ok.header();
  ok.channel(1, 0);
  ok.message(1);
  write_bytes(path("ok.mcap"), ok.b);
  const Summary s = read_summary(path("ok.mcap"));
  EXPECT_FALSE(s.has_footer);
  EXPECT_EQ(s.messages, 1u);
}

TEST_F(McapFile, StatisticsThatDisagreeAreMalformed) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 30);
  }
  Bytes b = read_bytes(path("run.mcap"));
  const std::size_t footer = b.size() - 8 - 29;
  // Find the Statistics group through the summary offsets and add one to its message_count.
  std::size_t stats = 0;
  for (std::size_t at = le(b, footer + 17, 8); at < footer; at += 26) {
    if (b[at + 9] == 0x0B) stats = le(b, at + 10, 8);
  }
  ASSERT_NE(stats, 0u);
  ASSERT_EQ(b[stats], 0x0B);
  put_le(b, stats + 9, le(b, stats + 9, 8) + 1, 8);
  write_bytes(path("stats.mcap"), b);
  expect_malformed(path("stats.mcap"), "summary CRC mismatch");  // the CRC notices first
  put_le(b, footer + 25, 0, 4);                                  // 0 = CRC not available
  write_bytes(path("stats.mcap"), b);
  expect_malformed(path("stats.mcap"), "message_count 31 but the file holds 30");
}

TEST_F(McapFile, CorruptionAndBadMagicAreMalformed) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 30);
  }
  const Bytes good = read_bytes(path("run.mcap"));
  Bytes b = good;
  // Inside the IDL text of the data-section Schema: only the data CRC can tell.
  const std::string idl_word = "heading";
  const auto hit = std::search(b.begin(), b.end(), idl_word.begin(), idl_word.end());
  ASSERT_NE(hit, b.end());
  *hit ^= 0x01;
  write_bytes(path("flip.mcap"), b);
  expect_malformed(path("flip.mcap"), "data section CRC mismatch");

  b = good;
  b[5] = '1';  // a future major version is not what we read
  write_bytes(path("magic.mcap"), b);
  expect_malformed(path("magic.mcap"), "does not start with the MCAP magic");

  b = good;
  b[b.size() - 1] = 'X';
  write_bytes(path("tail.mcap"), b);
  expect_malformed(path("tail.mcap"), "closing MCAP magic");

  b = good;
  const std::size_t footer = b.size() - 8 - 29;
  put_le(b, footer + 9, le(b, footer + 9, 8) + 1, 8);  // summary_start off by one
  put_le(b, footer + 25, 0, 4);
  write_bytes(path("start.mcap"), b);
  expect_malformed(path("start.mcap"), "summary_start");

  expect_malformed(path("missing.mcap"), "cannot open");
}

TEST_F(McapFile, WriterRefusesWhatItCannotDo) {
  try {
    Writer w(path("no/such/dir/run.mcap"));
    ADD_FAILURE() << "opened a file in a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir/run.mcap"), std::string::npos) << e.what();
  }
  Writer w(path("run.mcap"));
  EXPECT_THROW(w.add_channel(3, "t", "cdr"), std::invalid_argument);
  const Bytes p = payload(0);
  EXPECT_THROW(w.write(1, 0, 0, 0, p.data(), p.size()), std::invalid_argument);
  const auto s = w.add_schema("a", "omgidl", "struct a { long x; };");
  EXPECT_EQ(w.add_schema("a", "omgidl", "struct a { long x; };"), s);  // same schema, same id
  EXPECT_NE(w.add_schema("b", "omgidl", "struct b { long x; };"), s);
  w.close();
  w.close();  // idempotent
  EXPECT_THROW(w.write(1, 0, 0, 0, p.data(), p.size()), std::logic_error);
}

TEST_F(McapFile, EmptyRecordingIsValid) {
  { Writer w(path("empty.mcap")); }
  const Summary s = read_summary(path("empty.mcap"));
  EXPECT_TRUE(s.has_footer);
  EXPECT_TRUE(s.statistics_match);
  EXPECT_EQ(s.messages, 0u);
  EXPECT_EQ(s.first_log_time, 0u);
  EXPECT_TRUE(s.schemas.empty());
}

}  // namespace
}  // namespace uav::mcap
