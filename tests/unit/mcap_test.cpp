// MCAP writer and reader: round trip, the raw byte layout (chunks, message and chunk indexes,
// summary), chunk boundaries, time ranges read through the index, and what broken, unfinished
// or unchunked files read as.
#include "uav/mcap.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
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

// --- a reader of our own for the tests: the records by their lengths, chunks through libzstd
// directly, so the layout is checked without the library's reader ---------------------------

struct Record {
  std::uint8_t op = 0;
  std::size_t at = 0;       // offset of the opcode
  std::size_t content = 0;  // offset of the content
  std::uint64_t length = 0;
};

// The records of the file between the magics; the lengths must tile it exactly.
std::vector<Record> records_of(const Bytes& b) {
  std::vector<Record> out;
  std::size_t pos = 8;
  while (pos + 9 <= b.size() - 8) {
    Record r{b[pos], pos, pos + 9, le(b, pos + 1, 8)};
    out.push_back(r);
    pos += 9 + r.length;
  }
  EXPECT_EQ(pos, b.size() - 8) << "the record lengths do not tile the file";
  return out;
}

std::vector<Record> with_op(const std::vector<Record>& all, std::uint8_t op) {
  std::vector<Record> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out),
               [op](const Record& r) { return r.op == op; });
  return out;
}

struct RawChunk {
  std::uint64_t start = 0, end = 0, uncompressed_size = 0;
  std::uint32_t crc = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  Bytes records;  // uncompressed
};

RawChunk decode_chunk(const Bytes& b, const Record& r) {
  RawChunk c;
  std::size_t p = r.content;
  c.start = le(b, p, 8);
  c.end = le(b, p + 8, 8);
  c.uncompressed_size = le(b, p + 16, 8);
  c.crc = static_cast<std::uint32_t>(le(b, p + 24, 4));
  const std::uint64_t n = le(b, p + 28, 4);
  c.compression = std::string(b.begin() + p + 32, b.begin() + p + 32 + n);
  p += 32 + n;
  c.compressed_size = le(b, p, 8);
  const std::uint8_t* data = b.data() + p + 8;
  EXPECT_EQ(p + 8 + c.compressed_size, r.content + r.length);
  if (c.compression == "zstd") {
    c.records.resize(c.uncompressed_size);
    const std::size_t got =
        ZSTD_decompress(c.records.data(), c.records.size(), data, c.compressed_size);
    EXPECT_FALSE(ZSTD_isError(got)) << ZSTD_getErrorName(got);
    EXPECT_EQ(got, c.uncompressed_size);
  } else {
    EXPECT_EQ(c.compression, "");
    c.records.assign(data, data + c.compressed_size);
  }
  return c;
}

// The records inside a chunk's uncompressed records.
std::vector<Record> inner_records(const Bytes& records) {
  std::vector<Record> out;
  std::size_t pos = 0;
  while (pos + 9 <= records.size()) {
    Record r{records[pos], pos, pos + 9, le(records, pos + 1, 8)};
    out.push_back(r);
    pos += 9 + r.length;
  }
  EXPECT_EQ(pos, records.size());
  return out;
}

struct RawChunkIndex {
  std::uint64_t start = 0, end = 0, offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

RawChunkIndex decode_chunk_index(const Bytes& b, const Record& r) {
  RawChunkIndex x;
  std::size_t p = r.content;
  x.start = le(b, p, 8);
  x.end = le(b, p + 8, 8);
  x.offset = le(b, p + 16, 8);
  x.length = le(b, p + 24, 8);
  const std::uint64_t map_len = le(b, p + 32, 4);
  p += 36;
  for (std::size_t e = p; e < p + map_len; e += 10) {
    x.message_index_offsets[static_cast<std::uint16_t>(le(b, e, 2))] = le(b, e + 2, 8);
  }
  p += map_len;
  x.message_index_length = le(b, p, 8);
  const std::uint64_t n = le(b, p + 8, 4);
  x.compression = std::string(b.begin() + p + 12, b.begin() + p + 12 + n);
  p += 12 + n;
  x.compressed_size = le(b, p, 8);
  x.uncompressed_size = le(b, p + 8, 8);
  EXPECT_EQ(p + 16, r.content + r.length);
  return x;
}

// channel -> (log time, offset) of one MessageIndex record.
std::pair<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> decode_index(
    const Bytes& b, const Record& r) {
  const auto channel = static_cast<std::uint16_t>(le(b, r.content, 2));
  const std::uint64_t n = le(b, r.content + 2, 4);
  EXPECT_EQ(2 + 4 + n, r.length);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
  for (std::size_t e = r.content + 6; e < r.content + 6 + n; e += 16) {
    entries.emplace_back(le(b, e, 8), le(b, e + 8, 8));
  }
  return {channel, entries};
}

WriterOptions chunks_of(std::size_t size, Compression compression = Compression::kZstd) {
  WriterOptions o;
  o.chunk_size = size;
  o.compression = compression;
  return o;
}

// --- what the writer writes and the reader reads ---------------------------------------------

TEST_F(McapFile, RoundTripKeepsSchemasChannelsCountsAndTimes) {
  // GIVEN 2 schemas, 3 channels and 300 messages with increasing log times, default options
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
  // AND every message is in one zstd chunk (far less than a chunk of data), indexed
  EXPECT_EQ(s.chunks, 1u);
  EXPECT_EQ(s.messages_in_chunks, 300u);
  EXPECT_EQ(s.chunk_compression, (std::map<std::string, std::uint64_t>{{"zstd", 1}}));
  EXPECT_LT(s.chunk_compressed_bytes, s.chunk_uncompressed_bytes);
  EXPECT_TRUE(s.chunk_crcs_verified);
  EXPECT_TRUE(s.message_indexes_match);
  EXPECT_TRUE(s.chunk_index_match);
}

TEST_F(McapFile, MessagesReadBackInFileOrderWithTheirBytes) {
  for (const std::size_t chunk_size : {std::size_t{0}, std::size_t{512}, std::size_t{1} << 20}) {
    Written in;
    {
      Writer w(path("run.mcap"), chunks_of(chunk_size));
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
    EXPECT_EQ(i, in.messages.size()) << "chunk size " << chunk_size;
  }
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
  // Then the data section: one Chunk, a MessageIndex per channel, DataEnd; then the summary.
  std::vector<std::uint8_t> ops;
  for (const Record& r : records_of(b)) ops.push_back(r.op);
  EXPECT_EQ(ops, (std::vector<std::uint8_t>{0x01, 0x06, 0x07, 0x07, 0x07, 0x0F,        // data
                                            0x03, 0x03, 0x04, 0x04, 0x04, 0x0B, 0x08,  // summary
                                            0x0E, 0x0E, 0x0E, 0x0E, 0x02}));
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
  // Summary offsets: Schema, Channel, Statistics, ChunkIndex groups, each pointing at its records.
  std::vector<std::uint8_t> groups;
  for (std::size_t at = summary_offset_start; at < footer; at += 9 + 17) {
    ASSERT_EQ(b[at], 0x0E);
    ASSERT_EQ(le(b, at + 1, 8), 17u);
    const std::uint8_t op = b[at + 9];
    const std::uint64_t start = le(b, at + 10, 8);
    const std::uint64_t length = le(b, at + 18, 8);
    EXPECT_EQ(b.at(start), op);
    EXPECT_GT(length, 0u);
    // The group is exactly the records of that opcode.
    std::uint64_t covered = 0;
    for (std::size_t r = start; r < start + length; r += 9 + le(b, r + 1, 8)) {
      EXPECT_EQ(b.at(r), op);
      covered += 9 + le(b, r + 1, 8);
    }
    EXPECT_EQ(covered, length);
    groups.push_back(op);
  }
  EXPECT_EQ(groups, (std::vector<std::uint8_t>{0x03, 0x04, 0x0B, 0x08}));
}

TEST_F(McapFile, RawRecordFieldsFollowTheSpecLayout) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 30);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  const std::vector<Record> all = records_of(b);
  const std::vector<Record> chunk_records = with_op(all, 0x06);
  ASSERT_EQ(chunk_records.size(), 1u);
  // Chunk: start and end time, uncompressed size and CRC, compression, records (u64 length).
  const RawChunk chunk = decode_chunk(b, chunk_records[0]);
  EXPECT_EQ(chunk.compression, "zstd");
  EXPECT_EQ(chunk.start, 1'000'000'000u);
  EXPECT_EQ(chunk.end, 1'000'000'000u + 29u * 1'000'000u);
  EXPECT_EQ(chunk.records.size(), chunk.uncompressed_size);
  EXPECT_EQ(chunk.crc, crc32(chunk.records.data(), chunk.records.size()));
  // Inside: each channel's Schema (once) and Channel right before its first message.
  const std::vector<Record> inner = inner_records(chunk.records);
  std::vector<std::uint8_t> ops;
  for (const Record& r : inner) ops.push_back(r.op);
  ASSERT_GE(ops.size(), 8u);
  EXPECT_EQ(std::vector<std::uint8_t>(ops.begin(), ops.begin() + 8),
            (std::vector<std::uint8_t>{0x03, 0x04, 0x05, 0x03, 0x04, 0x05, 0x04, 0x05}));
  EXPECT_EQ(std::count(ops.begin(), ops.end(), 0x05), 30);
  EXPECT_EQ(std::count(ops.begin(), ops.end(), 0x03), 2);
  EXPECT_EQ(std::count(ops.begin(), ops.end(), 0x04), 3);
  const Bytes& r = chunk.records;

  // Schema: id u16, name, encoding, data as u32 length + bytes.
  std::size_t c = inner[0].content;
  EXPECT_EQ(le(r, c, 2), 1u);
  const std::string name = "uav::msgs::VehicleState";
  ASSERT_EQ(le(r, c + 2, 4), name.size());
  EXPECT_EQ(std::string(r.begin() + c + 6, r.begin() + c + 6 + name.size()), name);
  c += 6 + name.size();
  ASSERT_EQ(le(r, c, 4), 6u);
  EXPECT_EQ(std::string(r.begin() + c + 4, r.begin() + c + 10), "omgidl");
  ASSERT_EQ(le(r, c + 10, 4), kStateIdl.size());
  EXPECT_EQ(std::string(r.begin() + c + 14, r.begin() + c + 14 + kStateIdl.size()), kStateIdl);

  // Channel: id u16, schema_id u16, topic, message_encoding, metadata map (u32 byte length).
  c = inner[1].content;
  EXPECT_EQ(le(r, c, 2), 1u);
  EXPECT_EQ(le(r, c + 2, 2), 1u);
  const std::string topic = "uav/vehicle/state";
  ASSERT_EQ(le(r, c + 4, 4), topic.size());
  c += 8 + topic.size();
  ASSERT_EQ(le(r, c, 4), 3u);
  EXPECT_EQ(std::string(r.begin() + c + 4, r.begin() + c + 7), "cdr");
  c += 7;
  EXPECT_EQ(le(r, c, 4), 4u + 3u + 4u + 8u);  // {"qos": "reliable"}
  EXPECT_EQ(le(r, c + 4, 4), 3u);
  EXPECT_EQ(std::string(r.begin() + c + 8, r.begin() + c + 11), "qos");

  // Message: channel_id u16, sequence u32, log_time u64, publish_time u64, then the data.
  std::vector<Record> messages = with_op(inner, 0x05);
  c = messages[4].content;  // message i = 4: channel 2, sequence 1
  EXPECT_EQ(le(r, c, 2), 2u);
  EXPECT_EQ(le(r, c + 2, 4), 1u);
  EXPECT_EQ(le(r, c + 6, 8), 1'000'000'000u + 4u * 1'000'000u);
  EXPECT_EQ(le(r, c + 14, 8), 1'000'000'000u + 4u * 1'000'000u - 500u);
  EXPECT_EQ(le(r, c - 8, 8), 22u + payload(4).size());
  EXPECT_EQ(Bytes(r.begin() + c + 22, r.begin() + c + 22 + payload(4).size()), payload(4));

  // MessageIndex (after the chunk, one per channel in channel order): channel_id u16, then
  // (log_time u64, offset u64) pairs as an array with a u32 byte length.
  const std::vector<Record> indexes = with_op(all, 0x07);
  ASSERT_EQ(indexes.size(), 3u);
  EXPECT_EQ(indexes[0].at, chunk_records[0].at + 9 + chunk_records[0].length);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto [channel, entries] = decode_index(b, indexes[k]);
    EXPECT_EQ(channel, k + 1);
    ASSERT_EQ(entries.size(), 10u);
    for (std::size_t e = 0; e < entries.size(); ++e) {
      EXPECT_EQ(entries[e].first, 1'000'000'000u + (3 * e + k) * 1'000'000u);
      EXPECT_EQ(entries[e].second, messages[3 * e + k].at);
    }
  }

  // Statistics: message_count u64, schema_count u16, channel_count u32, attachment, metadata
  // and chunk counts u32, start and end time u64, channel_message_counts map<u16, u64>.
  c = with_op(all, 0x0B).at(0).content;
  EXPECT_EQ(le(b, c, 8), 30u);
  EXPECT_EQ(le(b, c + 8, 2), 2u);
  EXPECT_EQ(le(b, c + 10, 4), 3u);
  EXPECT_EQ(le(b, c + 14, 4) + le(b, c + 18, 4), 0u);
  EXPECT_EQ(le(b, c + 22, 4), 1u);  // one chunk
  EXPECT_EQ(le(b, c + 26, 8), 1'000'000'000u);
  EXPECT_EQ(le(b, c + 34, 8), 1'000'000'000u + 29u * 1'000'000u);
  ASSERT_EQ(le(b, c + 42, 4), 3u * 10u);
  EXPECT_EQ(le(b, c + 46, 2), 1u);
  EXPECT_EQ(le(b, c + 48, 8), 10u);

  // ChunkIndex: where the chunk and its message indexes are, compression and sizes.
  const std::vector<Record> chunk_indexes = with_op(all, 0x08);
  ASSERT_EQ(chunk_indexes.size(), 1u);
  const RawChunkIndex x = decode_chunk_index(b, chunk_indexes[0]);
  EXPECT_EQ(x.start, chunk.start);
  EXPECT_EQ(x.end, chunk.end);
  EXPECT_EQ(x.offset, chunk_records[0].at);
  EXPECT_EQ(x.length, 9 + chunk_records[0].length);
  EXPECT_EQ(x.message_index_offsets,
            (std::map<std::uint16_t, std::uint64_t>{
                {1, indexes[0].at}, {2, indexes[1].at}, {3, indexes[2].at}}));
  EXPECT_EQ(x.message_index_length, indexes[2].content + indexes[2].length - indexes[0].at);
  EXPECT_EQ(x.compression, "zstd");
  EXPECT_EQ(x.compressed_size, chunk.compressed_size);
  EXPECT_EQ(x.uncompressed_size, chunk.uncompressed_size);
}

TEST_F(McapFile, ChunksEndOnceTheyHoldChunkSizeBytes) {
  // GIVEN a 4 KiB chunk size and 2000 messages of 30-34 bytes (about 100 KB of records)
  Written in;
  {
    Writer w(path("run.mcap"), chunks_of(4096));
    in = write_run(w, 2000);
    EXPECT_GT(w.chunk_count(), 20u);  // the chunks are written as they fill
  }
  const Bytes b = read_bytes(path("run.mcap"));
  const std::vector<Record> all = records_of(b);
  const std::vector<Record> chunks = with_op(all, 0x06);
  const std::vector<Record> chunk_indexes = with_op(all, 0x08);
  ASSERT_GT(chunks.size(), 20u);
  ASSERT_EQ(chunk_indexes.size(), chunks.size());
  // THEN every chunk but the last ends with the message that took it to 4 KiB, no later; each
  // is zstd, its time range is that of its messages, and the messages of the chunks in order
  // are those written.
  std::size_t next = 0;
  for (std::size_t k = 0; k < chunks.size(); ++k) {
    const RawChunk c = decode_chunk(b, chunks[k]);
    EXPECT_EQ(c.compression, "zstd") << k;
    EXPECT_EQ(c.crc, crc32(c.records.data(), c.records.size()));
    if (k + 1 < chunks.size()) {
      EXPECT_GE(c.uncompressed_size, 4096u) << k;
      EXPECT_LT(c.uncompressed_size, 4096u + 9 + 22 + 34) << k;
    } else {
      EXPECT_GT(c.uncompressed_size, 0u);
    }
    std::uint64_t first = ~0ull, last = 0;
    for (const Record& r : with_op(inner_records(c.records), 0x05)) {
      ASSERT_LT(next, in.messages.size());
      const std::uint64_t t = le(c.records, r.content + 6, 8);
      EXPECT_EQ(t, in.messages[next].log_time_ns);
      EXPECT_EQ(le(c.records, r.content, 2), in.messages[next].channel_id);
      first = std::min(first, t);
      last = std::max(last, t);
      ++next;
    }
    EXPECT_EQ(c.start, first);
    EXPECT_EQ(c.end, last);
    const RawChunkIndex x = decode_chunk_index(b, chunk_indexes[k]);
    EXPECT_EQ(x.offset, chunks[k].at);
    EXPECT_EQ(x.start, first);
    EXPECT_EQ(x.end, last);
    EXPECT_EQ(x.uncompressed_size, c.uncompressed_size);
  }
  EXPECT_EQ(next, in.messages.size());
  // AND the library's reader agrees, every index checked
  const Summary s = read_summary(path("run.mcap"));
  EXPECT_EQ(s.chunks, chunks.size());
  EXPECT_EQ(s.messages, 2000u);
  EXPECT_TRUE(s.chunk_crcs_verified && s.message_indexes_match && s.chunk_index_match);
  EXPECT_TRUE(s.statistics_match);
}

TEST_F(McapFile, TheIndexAgreesWithTheMessages) {
  // GIVEN a file of many chunks
  Written in;
  {
    Writer w(path("run.mcap"), chunks_of(2048));
    in = write_run(w, 1500);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  const std::vector<Record> all = records_of(b);
  // THEN through the ChunkIndex records alone (as a seeking reader goes), every message index
  // entry points at a Message of its channel with its log time, and together they name every
  // message exactly once
  std::map<std::uint16_t, std::vector<std::uint64_t>> indexed;  // channel -> log times
  std::size_t entries = 0;
  for (const Record& ci : with_op(all, 0x08)) {
    const RawChunkIndex x = decode_chunk_index(b, ci);
    ASSERT_EQ(b.at(x.offset), 0x06);
    const Record chunk{0x06, x.offset, x.offset + 9, le(b, x.offset + 1, 8)};
    EXPECT_EQ(x.length, 9 + chunk.length);
    const RawChunk c = decode_chunk(b, chunk);
    std::uint64_t index_bytes = 0;
    for (const auto& [channel, offset] : x.message_index_offsets) {
      ASSERT_EQ(b.at(offset), 0x07);
      const Record mi{0x07, offset, offset + 9, le(b, offset + 1, 8)};
      index_bytes += 9 + mi.length;
      const auto [ch, list] = decode_index(b, mi);
      EXPECT_EQ(ch, channel);
      for (const auto& [t, at] : list) {
        ASSERT_LT(at + 9 + 22, c.records.size());
        EXPECT_EQ(c.records[at], 0x05);
        EXPECT_EQ(le(c.records, at + 9, 2), channel);
        EXPECT_EQ(le(c.records, at + 9 + 6, 8), t);
        EXPECT_GE(t, x.start);
        EXPECT_LE(t, x.end);
        indexed[channel].push_back(t);
        ++entries;
      }
    }
    EXPECT_EQ(index_bytes, x.message_index_length);
    // The message indexes follow the chunk directly.
    EXPECT_EQ(x.message_index_offsets.begin()->second, x.offset + x.length);
  }
  EXPECT_EQ(entries, in.messages.size());
  std::map<std::uint16_t, std::vector<std::uint64_t>> written;
  for (const Message& m : in.messages) written[m.channel_id].push_back(m.log_time_ns);
  EXPECT_EQ(indexed, written);
}

TEST_F(McapFile, ATimeRangeIsReadThroughTheChunkIndex) {
  // GIVEN 3000 messages 1 ms apart (3 s) in chunks of 2 KiB: some 50 chunks
  Written in;
  {
    Writer w(path("run.mcap"), chunks_of(2048));
    in = write_run(w, 3000);
  }
  const std::uint64_t t0 = 1'000'000'000;
  const std::uint64_t from = t0 + 1'200'000'000, to = t0 + 1'500'000'000;  // 1.2 s to 1.5 s
  // WHEN the range is read
  std::vector<std::size_t> got;  // indexes into the messages written
  const RangeRead r = read_range(path("run.mcap"), from, to, [&](const Message& m) {
    const std::size_t i = static_cast<std::size_t>((m.log_time_ns - t0) / 1'000'000);
    ASSERT_LT(i, in.messages.size());
    EXPECT_EQ(m.channel_id, in.messages[i].channel_id);
    EXPECT_EQ(m.sequence, in.messages[i].sequence);
    EXPECT_EQ(Bytes(m.data, m.data + m.size), in.payloads[i]);
    got.push_back(i);
  });
  // THEN exactly the messages of the range (both ends included) came, in order, and only the
  // chunks that overlap it were read
  std::vector<std::size_t> want;
  for (std::size_t i = 1200; i <= 1500; ++i) want.push_back(i);
  EXPECT_EQ(got, want);
  EXPECT_TRUE(r.indexed);
  EXPECT_GT(r.chunks, 40u);
  EXPECT_GE(r.chunks_read, 1u);
  EXPECT_LE(r.chunks_read, r.chunks / 5);
  EXPECT_EQ(r.messages, want.size());
  EXPECT_EQ(r.message_count.at(1) + r.message_count.at(2) + r.message_count.at(3), want.size());
  EXPECT_EQ(r.message_count.at(1), 101u);  // i = 1200, 1203, ..., 1500
  EXPECT_EQ(r.channels.at(2).topic, "uav/target/state");
  // AND a range before or after every message yields nothing and reads no chunk
  const RangeRead none = read_range(path("run.mcap"), 0, t0 - 1, nullptr);
  EXPECT_EQ(none.messages, 0u);
  EXPECT_EQ(none.chunks_read, 0u);
  // AND the same range of an unchunked file is found by a scan, with the same messages
  {
    Writer w(path("flat.mcap"), chunks_of(0));
    write_run(w, 3000);
  }
  std::vector<std::size_t> scanned;
  const RangeRead flat = read_range(path("flat.mcap"), from, to, [&](const Message& m) {
    scanned.push_back(static_cast<std::size_t>((m.log_time_ns - t0) / 1'000'000));
  });
  EXPECT_FALSE(flat.indexed);
  EXPECT_EQ(scanned, want);
  EXPECT_EQ(flat.message_count, r.message_count);
}

TEST_F(McapFile, UncompressedChunksAndTinyChunksAreStoredAsIs) {
  // GIVEN chunks without compression, and (zstd) chunks too small to be worth compressing
  {
    Writer w(path("plain.mcap"), chunks_of(4096, Compression::kNone));
    write_run(w, 500);
  }
  {
    Writer w(path("tiny.mcap"), chunks_of(200));
    write_run(w, 100);
  }
  // THEN both store their records uncompressed (compression ""), indexed as ever
  for (const char* name : {"plain.mcap", "tiny.mcap"}) {
    const Summary s = read_summary(path(name));
    EXPECT_GT(s.chunks, 1u) << name;
    EXPECT_EQ(s.chunk_compression, (std::map<std::string, std::uint64_t>{{"", s.chunks}})) << name;
    EXPECT_EQ(s.chunk_compressed_bytes, s.chunk_uncompressed_bytes) << name;
    EXPECT_TRUE(s.message_indexes_match && s.chunk_index_match && s.statistics_match) << name;
  }
}

TEST_F(McapFile, UnchunkedFilesOfEarlierRunsStillRead) {
  // GIVEN a file as this project wrote before: no chunks, no index
  Written in;
  {
    Writer w(path("old.mcap"), chunks_of(0));
    in = write_run(w, 300);
  }
  const Bytes b = read_bytes(path("old.mcap"));
  const std::vector<Record> all = records_of(b);
  EXPECT_TRUE(with_op(all, 0x06).empty());
  EXPECT_TRUE(with_op(all, 0x08).empty());
  EXPECT_EQ(with_op(all, 0x05).size(), 300u);
  // THEN it reads completely, reported as unchunked
  const Summary s = read_summary(path("old.mcap"));
  EXPECT_EQ(s.messages, 300u);
  EXPECT_EQ(s.message_count, in.counts);
  EXPECT_EQ(s.chunks, 0u);
  EXPECT_FALSE(s.message_indexes_match);
  EXPECT_FALSE(s.chunk_index_match);
  EXPECT_TRUE(s.has_footer && s.statistics_match && s.data_crc_verified);
}

TEST_F(McapFile, TruncatedFileIsMalformed) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 300);
  }
  const Bytes b = read_bytes(path("run.mcap"));
  // Cut in the middle (inside the Chunk record), inside the Footer, and inside the last magic.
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
    w.flush();  // ends the chunk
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
  EXPECT_EQ(s.chunks, 1u);
  EXPECT_TRUE(s.chunk_crcs_verified);
  EXPECT_TRUE(s.message_indexes_match);  // the flush wrote them with the chunk
  EXPECT_FALSE(s.chunk_index_match);     // that is in the summary, not written yet
  // AND every message comes back with its bytes
  std::size_t i = 0;
  read_messages(path("interrupted.mcap"), [&](const Message& m) {
    ASSERT_LT(i, in.payloads.size());
    EXPECT_EQ(m.log_time_ns, in.messages[i].log_time_ns);
    EXPECT_EQ(Bytes(m.data, m.data + m.size), in.payloads[i]);
    ++i;
  });
  EXPECT_EQ(i, 200u);
  // AND a time range is read by a scan (no summary to seek by)
  const RangeRead r = read_range(path("interrupted.mcap"), 0, ~0ull, nullptr);
  EXPECT_FALSE(r.indexed);
  EXPECT_EQ(r.messages, 200u);
  // AND the finished file has the extra message, in a second chunk
  const Summary done = read_summary(path("run.mcap"));
  EXPECT_EQ(done.messages, 201u);
  EXPECT_EQ(done.chunks, 2u);
}

TEST_F(McapFile, AKilledWriterLeavesEveryFullChunk) {
  // GIVEN far more than one chunk of messages and no flush
  Writer w(path("run.mcap"), chunks_of(64 * 1024));
  const Bytes big(1000, 0xAB);
  w.add_schema("uav::msgs::Blob", "omgidl", "struct Blob { sequence<octet> data; };");
  const auto ch = w.add_channel(1, "blob", "cdr");
  for (std::uint32_t i = 0; i < 500; ++i) w.write(ch, i, i, i, big.data(), big.size());
  // WHEN a copy is taken as if the process had died here
  fs::copy_file(path("run.mcap"), path("killed.mcap"));
  // THEN it reads as unfinished, holding the messages of the chunks written and no more: the
  // open chunk was in memory only
  const Summary s = read_summary(path("killed.mcap"));
  EXPECT_FALSE(s.has_footer);
  EXPECT_EQ(s.chunks, w.chunk_count());
  EXPECT_GE(s.chunks, 6u);  // 500 KB of messages in 64 KiB chunks
  EXPECT_EQ(s.messages, s.messages_in_chunks);
  EXPECT_GE(s.messages, 6u * 64u);
  EXPECT_LT(s.messages, 500u);
  EXPECT_TRUE(s.message_indexes_match);
  w.close();
  EXPECT_EQ(read_summary(path("run.mcap")).messages, 500u);
}

TEST_F(McapFile, AFileCutInsideAChunkReadsUpToItWhenToldTo) {
  // GIVEN a file of several whole chunks, cut in the middle of the next (a writer killed while
  // the operating system took the chunk)
  Bytes big(1000);  // bytes that do not compress, new for each message
  std::uint32_t x = 12345;
  const auto next = [&]() -> const Bytes& {
    for (auto& b : big) b = static_cast<std::uint8_t>((x = x * 1103515245u + 12345u) >> 24);
    return big;
  };
  std::uint64_t whole = 0, chunks = 0;
  {
    Writer w(path("run.mcap"), chunks_of(64 * 1024));
    const auto ch = w.add_channel(0, "blob", "cdr");
    for (std::uint32_t i = 0; i < 300; ++i) w.write(ch, i, i, i, next().data(), big.size());
    w.flush();
    whole = fs::file_size(path("run.mcap"));
    chunks = w.chunk_count();
    for (std::uint32_t i = 300; i < 400; ++i) w.write(ch, i, i, i, next().data(), big.size());
  }
  fs::copy_file(path("run.mcap"), path("cut.mcap"));
  ASSERT_GT(fs::file_size(path("cut.mcap")), whole + 64 * 1024);
  fs::resize_file(path("cut.mcap"), whole + 5000);
  // WHEN it is read as it is THEN the cut is an error naming it
  EXPECT_THROW(read_summary(path("cut.mcap")), std::runtime_error);
  // WHEN it is read tolerating a cut THEN every message of the whole chunks comes back, the
  // chunk cut short is left, and the bytes left unread are told
  ReadOptions o;
  o.tolerate_cut = true;
  std::uint32_t n = 0;
  const Summary s = read_messages(path("cut.mcap"), [&](const Message& m) {
    EXPECT_EQ(m.sequence, n);
    ++n;
  }, o);
  EXPECT_EQ(n, 300u);
  EXPECT_EQ(s.messages, 300u);
  EXPECT_EQ(s.chunks, chunks);
  EXPECT_FALSE(s.has_footer);
  EXPECT_EQ(s.cut_bytes, 5000u);
  // AND a file that ends at a record boundary has nothing cut
  fs::resize_file(path("cut.mcap"), whole);
  EXPECT_EQ(read_messages(path("cut.mcap"), nullptr, o).cut_bytes, 0u);
  EXPECT_EQ(read_summary(path("cut.mcap")).messages, 300u);
}

TEST_F(McapFile, MetadataAndAttachmentsReadBackIndexedAndCounted) {
  // GIVEN a chunked file with messages, a Metadata record and an Attachment between its chunks
  const Bytes yaml = {'r', 'u', 'n', ':', '\n'};
  {
    Writer w(path("run.mcap"), chunks_of(64 * 1024));
    write_run(w, 50);
    w.write_metadata("run", {{"scenario", "scenario3"}, {"seed", "5678"}});
    w.write_attachment("scenario.yaml", "application/yaml", 1, 2, yaml.data(), yaml.size());
    const Bytes more = payload(3);
    w.write(1, 999, 9'000'000'000, 9'000'000'000, more.data(), more.size());
  }
  // WHEN it is read THEN both come back as written, the statistics count them, and every
  // index (chunks, attachment, metadata) agrees with the file
  const Summary s = read_summary(path("run.mcap"));
  ASSERT_EQ(s.metadata.size(), 1u);
  EXPECT_EQ(s.metadata[0].name, "run");
  EXPECT_EQ(s.metadata[0].entries.at("scenario"), "scenario3");
  EXPECT_EQ(s.metadata[0].entries.at("seed"), "5678");
  ASSERT_EQ(s.attachments.size(), 1u);
  EXPECT_EQ(s.attachments[0].name, "scenario.yaml");
  EXPECT_EQ(s.attachments[0].media_type, "application/yaml");
  EXPECT_EQ(s.attachments[0].log_time_ns, 1u);
  EXPECT_EQ(s.attachments[0].create_time_ns, 2u);
  EXPECT_EQ(s.attachments[0].data, yaml);
  EXPECT_TRUE(s.has_footer);
  EXPECT_TRUE(s.statistics_match);
  EXPECT_TRUE(s.chunk_index_match);
  EXPECT_TRUE(s.summary_crc_verified);
  EXPECT_EQ(s.messages, 51u);
  EXPECT_EQ(s.chunks, 2u);  // the open chunk was written before the metadata
  // AND an attachment whose bytes were changed fails its CRC
  Bytes file = read_bytes(path("run.mcap"));
  const auto at = std::search(file.begin(), file.end(), yaml.begin(), yaml.end());
  ASSERT_NE(at, file.end());
  *at = 'R';
  write_bytes(path("bad.mcap"), file);
  EXPECT_THROW(read_summary(path("bad.mcap")), std::runtime_error);
}

TEST_F(McapFile, TheWritersMemoryIsOneChunk) {
  // GIVEN 20 MB of messages through 256 KiB chunks
  Writer w(path("run.mcap"), chunks_of(256 * 1024));
  const Bytes p(1000, 0x5A);
  const auto ch = w.add_channel(0, "blob", "cdr");
  std::size_t most = 0;
  for (std::uint32_t i = 0; i < 20000; ++i) {
    w.write(ch, i, 1000ull * i, 1000ull * i, p.data(), p.size());
    most = std::max(most, w.buffered_bytes());
  }
  // THEN what it holds never exceeds a few chunks' worth (records, compressed copy, index)
  EXPECT_LT(most, 4u * 256u * 1024u);
  EXPECT_GE(w.chunk_count(), 70u);
  w.close();
  const Summary s = read_summary(path("run.mcap"));
  EXPECT_EQ(s.messages, 20000u);
  EXPECT_TRUE(s.chunk_index_match);
}

TEST_F(McapFile, AWriteErrorNamesTheFileAndCutsItBackToTheLastChunk) {
  // GIVEN a device that takes nothing
  try {
    Writer w("/dev/full");
    ADD_FAILURE() << "/dev/full took the header";
  } catch (const std::runtime_error& e) {
    // THEN the error is "PATH: CAUSE"
    EXPECT_EQ(std::string(e.what()), "/dev/full: No space left on device");
  }
  // GIVEN a file size limit (as a full disk would stop the writer) hit in the middle of a chunk
  struct rlimit old {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);  // the write then fails with EFBIG
  std::string error;
  std::uint64_t chunks_before_failure = 0;
  {
    Writer w(path("run.mcap"), chunks_of(16 * 1024, Compression::kNone));
    const auto ch = w.add_channel(0, "blob", "cdr");
    const Bytes p(500, 0x11);
    struct rlimit limit = old;
    limit.rlim_cur = 100'000;  // six chunks and a bit
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
    try {
      for (std::uint32_t i = 0; i < 1000; ++i) {
        w.write(ch, i, i, i, p.data(), p.size());
        chunks_before_failure = w.chunk_count();
      }
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    setrlimit(RLIMIT_FSIZE, &old);
    // AND every later call says the same
    EXPECT_THROW(w.flush(), std::runtime_error);
    try {
      w.close();
      ADD_FAILURE() << "close() after a write error did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), error);
    }
  }
  std::signal(SIGXFSZ, previous);
  EXPECT_EQ(error, path("run.mcap") + ": " + std::strerror(EFBIG));
  // THEN the file ends at its last complete chunk: an unfinished file that reads, not a
  // truncated one
  EXPECT_LE(fs::file_size(path("run.mcap")), 100'000u);
  const Summary s = read_summary(path("run.mcap"));
  EXPECT_FALSE(s.has_footer);
  EXPECT_EQ(s.chunks, chunks_before_failure);
  EXPECT_GE(s.chunks, 5u);
  EXPECT_TRUE(s.message_indexes_match);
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
    Writer w(path("run.mcap"), "x-uav");
    write_run(w, 30);
  }
  const Bytes good = read_bytes(path("run.mcap"));
  const std::vector<Record> all = records_of(good);
  Bytes b = good;
  // Inside the Header's profile (data section, outside any chunk): only the data CRC can tell.
  b[21] ^= 0x01;
  write_bytes(path("flip.mcap"), b);
  expect_malformed(path("flip.mcap"), "data section CRC mismatch");

  // Inside the compressed records of the chunk: zstd or the chunk's CRC tells, before the data
  // CRC at the end of the data section would.
  const Record chunk = with_op(all, 0x06).at(0);
  b = good;
  b[chunk.content + chunk.length - 20] ^= 0x40;
  write_bytes(path("chunk.mcap"), b);
  expect_malformed(path("chunk.mcap"), "Chunk record at offset " + std::to_string(chunk.at));

  // An uncompressed chunk whose records changed: its CRC.
  {
    Writer w(path("plain.mcap"), chunks_of(1 << 20, Compression::kNone));
    write_run(w, 30);
  }
  b = read_bytes(path("plain.mcap"));
  const Record plain = with_op(records_of(b), 0x06).at(0);
  b[plain.content + plain.length - 3] ^= 0x01;  // a payload byte of the last message
  write_bytes(path("plain.mcap"), b);
  expect_malformed(path("plain.mcap"), "chunk CRC mismatch");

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

TEST_F(McapFile, IndexesThatDisagreeWithTheChunksAreMalformed) {
  {
    Writer w(path("run.mcap"));
    write_run(w, 30);
  }
  const Bytes good = read_bytes(path("run.mcap"));
  const std::vector<Record> all = records_of(good);
  const std::size_t footer = good.size() - 8 - 29;
  const Record data_end = with_op(all, 0x0F).at(0);
  // A MessageIndex entry one byte off (its CRCs zeroed: "not available", so the index check is
  // what remains).
  Bytes b = good;
  const Record index = with_op(all, 0x07).at(1);
  put_le(b, index.content + 6 + 16 + 8, le(b, index.content + 6 + 16 + 8, 8) + 1, 8);
  put_le(b, data_end.content, 0, 4);
  write_bytes(path("index.mcap"), b);
  expect_malformed(path("index.mcap"), "does not match the messages of the chunk");
  // ... which the seeking reader finds too, as the entry does not point at a Message
  try {
    read_range(path("index.mcap"), 0, ~0ull, nullptr);
    ADD_FAILURE() << "the range read took a wrong message index";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no Message record starts"), std::string::npos)
        << e.what();
  }
  // A chunk without any message index is legal, just unindexed.
  b = Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(with_op(all, 0x07)[0].at));
  write_bytes(path("noindex.mcap"), b);
  const Summary s = read_summary(path("noindex.mcap"));
  EXPECT_EQ(s.messages, 30u);
  EXPECT_FALSE(s.message_indexes_match);
  // A ChunkIndex whose uncompressed_size is off (summary CRC zeroed).
  b = good;
  const Record ci = with_op(all, 0x08).at(0);
  put_le(b, ci.content + ci.length - 8, le(b, ci.content + ci.length - 8, 8) + 1, 8);
  put_le(b, footer + 25, 0, 4);
  write_bytes(path("chunkindex.mcap"), b);
  expect_malformed(path("chunkindex.mcap"), "ChunkIndex 0");
  try {
    read_range(path("chunkindex.mcap"), 0, ~0ull, nullptr);
    ADD_FAILURE() << "the range read took a wrong chunk index";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does not match Chunk record"), std::string::npos)
        << e.what();
  }
  // Statistics counting one chunk too many.
  b = good;
  const Record stats = with_op(all, 0x0B).at(0);
  put_le(b, stats.content + 22, 2, 4);
  put_le(b, footer + 25, 0, 4);
  write_bytes(path("stats.mcap"), b);
  expect_malformed(path("stats.mcap"), "chunk_count 2 but the file holds 1");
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
  EXPECT_EQ(s.chunks, 0u);
  // A channel without messages is in the summary only.
  {
    Writer w(path("quiet.mcap"));
    w.add_channel(w.add_schema("a", "omgidl", "struct a { long x; };"), "quiet", "cdr");
  }
  const Summary q = read_summary(path("quiet.mcap"));
  EXPECT_EQ(q.channels.size(), 1u);
  EXPECT_EQ(q.message_count.at(1), 0u);
  EXPECT_TRUE(q.statistics_match);
  EXPECT_EQ(read_range(path("quiet.mcap"), 0, ~0ull, nullptr).messages, 0u);
}

}  // namespace
}  // namespace uav::mcap
