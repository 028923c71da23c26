// A small MCAP writer and reader (MCAP specification, major version 0: https://mcap.dev/spec),
// standard library only.
//
// What the Writer produces (integers little-endian, every record = opcode u8 + content length u64
// + content, strings = u32 length + bytes, maps = u32 byte length + entries):
//
//   Magic "\x89MCAP0\r\n", Header(profile, library)
//   data section:    Schema and Channel records as they are added, unchunked Message records,
//                    DataEnd(CRC-32 of every byte before it, leading magic included)
//   summary section: every Schema, every Channel, one Statistics record (grouped by opcode)
//   summary offsets: one SummaryOffset record per summary group
//   Footer(summary_start, summary_offset_start, CRC-32 of the bytes from summary_start through
//          the footer's summary_offset_start field), Magic
//
// Messages are not chunked, so there are no Chunk, MessageIndex or ChunkIndex records: that is
// valid MCAP, readers just scan the data section instead of seeking by time. Attachments and
// Metadata are not written. The Writer hands the file whole records only (buffered, written at
// record boundaries), so a run that dies before close() leaves a data section that reads back
// up to the last buffer written; flush() makes that point explicit.
//
// The reader walks a file record by record and checks what the Writer promises (see Summary).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace uav::mcap {

struct SchemaInfo {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  // e.g. "omgidl"
  std::string data;      // e.g. the IDL text
};

struct ChannelInfo {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0 = no schema
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

// CRC-32 as MCAP (and zlib) define it; chains like zlib: crc32(b, n, crc32(a, m)) is the CRC of
// a followed by b.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

class Writer {
 public:
  // Creates (truncates) the file and writes the magic and the Header. Throws std::runtime_error
  // naming the path if the file cannot be opened.
  explicit Writer(const std::string& path, const std::string& profile = "");
  ~Writer();  // closes if not closed; errors are swallowed, call close() to see them
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids start at 1. An identical schema added twice gets its first id back.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  // schema_id must come from add_schema (or be 0 for no schema); throws std::invalid_argument.
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  // channel_id must come from add_channel; throws std::invalid_argument otherwise. Throws
  // std::runtime_error "PATH: CAUSE" (errno's text, e.g. "No space left on device") when the
  // file does not take a full buffer; so do flush() and close().
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);
  // Hands every record written so far to the operating system, so the file (still without its
  // summary and footer) survives this process dying. It does not sync to disk.
  void flush();
  // Writes DataEnd, the summary section, the summary offsets, the Footer and the closing magic.
  // Idempotent. Throws std::runtime_error if the file cannot be written.
  void close();

  const std::string& path() const { return path_; }
  std::uint64_t message_count() const { return messages_; }

 private:
  std::size_t begin_record(std::uint8_t opcode);
  void end_record(std::size_t length_at);
  void put_schema(const SchemaInfo& s);
  void put_channel(const ChannelInfo& c);
  void write_buffer();  // buffer_ -> file, data-section CRC updated
  void finish();        // close() without the fclose
  void require_open() const;

  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<std::uint8_t> buffer_;  // whole records not yet handed to the file
  std::uint64_t written_ = 0;         // bytes handed to the file
  std::uint32_t data_crc_ = 0;        // CRC-32 of those bytes
  std::vector<SchemaInfo> schemas_;   // index = id - 1
  std::vector<ChannelInfo> channels_;
  std::vector<std::uint64_t> channel_counts_;
  std::uint64_t messages_ = 0;
  std::uint64_t start_time_ = 0;
  std::uint64_t end_time_ = 0;
};

// One Message record; data points into the reader's buffer and is valid during the callback only.
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct Summary {
  std::string profile;
  std::string library;
  std::map<std::uint16_t, SchemaInfo> schemas;
  std::map<std::uint16_t, ChannelInfo> channels;
  std::map<std::uint16_t, std::uint64_t> message_count;  // counted; every channel has an entry
  std::uint64_t messages = 0;
  std::uint64_t first_log_time = 0;  // earliest log time, 0 without messages
  std::uint64_t last_log_time = 0;   // latest log time, 0 without messages
  // Log times never decrease within a channel (equal times are fine); channels may interleave.
  bool log_times_monotonic = true;
  std::string non_monotonic;  // the first decrease found, for messages
  // false = the file stops at a record boundary before its Footer: what an interrupted run
  // leaves. Everything above is then counted from the data section that is there.
  bool has_footer = false;
  bool has_data_end = false;
  bool statistics_match = false;      // a Statistics record was there and agreed (else it throws)
  bool data_crc_verified = false;     // DataEnd carried a non-zero CRC and it matched
  bool summary_crc_verified = false;  // the Footer carried a non-zero CRC and it matched
};

using MessageCallback = std::function<void(const Message&)>;

// Walks the whole file and calls on_message (may be empty) for each Message in file order.
// Throws std::runtime_error naming the path and the offset on a malformed file: bad magic at
// either end, a record cut short or overrunning its length, a Message on an unknown channel, a
// Channel on an unknown schema, a redefined id, a record in the wrong section, Statistics that
// disagree with the counted messages, Footer offsets that do not point at the summary and its
// offsets, a CRC mismatch, Chunk records (not supported here). Non-monotonic log times are
// reported in the Summary, not thrown: they are legal MCAP, just not what we record.
Summary read_messages(const std::string& path, const MessageCallback& on_message);
Summary read_summary(const std::string& path);

}  // namespace uav::mcap
