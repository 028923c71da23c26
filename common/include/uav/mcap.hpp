// A small MCAP writer and reader (MCAP specification, major version 0: https://mcap.dev/spec),
// on the standard library and libzstd.
//
// What the Writer produces, as the reference writers (the MCAP C++ library) do (integers
// little-endian, every record = opcode u8 + content length u64 + content, strings = u32 length
// + bytes, maps and arrays = u32 byte length + entries):
//
//   Magic "\x89MCAP0\r\n", Header(profile, library)
//   data section:    Chunk records, each holding about chunk_size bytes of records: a channel's
//                    Schema (once per file) and Channel (once) right before its first Message,
//                    then Messages; compressed with zstd (kept uncompressed when that saves
//                    less than 2 %, or under 1 KiB, as the reference does), with the CRC-32 of
//                    the uncompressed records. After each Chunk, one MessageIndex record per
//                    channel in it (log time -> offset of the Message in the uncompressed
//                    records). DataEnd(CRC-32 of every byte before it, leading magic included).
//   summary section: every Schema, every Channel, one Statistics record, one ChunkIndex per
//                    chunk (where the chunk and its message indexes are, compression, sizes,
//                    first and last log time), grouped by opcode
//   summary offsets: one SummaryOffset record per summary group
//   Footer(summary_start, summary_offset_start, CRC-32 of the bytes from summary_start through
//          the footer's summary_offset_start field), Magic
//
// A reader that seeks (Foxglove, the MCAP libraries, read_range below) reads the footer, the
// summary, and then only the chunks of the time range it wants. Attachments and Metadata
// (write_attachment, write_metadata) go between chunks, indexed in the summary.
//
// The Writer hands the file whole records only: a chunk is written once it is full (or on
// flush() and close()), with its message indexes. A run that dies before close() leaves a file
// that reads back up to the last complete chunk written; the open chunk, in memory, is lost.
// The Writer's memory is bounded by one chunk (its records, compressed copy and message index),
// plus one ChunkIndex entry per chunk written.
//
// chunk_size 0 writes no chunks: every record straight in the data section, without index (what
// this project wrote before; still valid MCAP, read here as well).
//
// The reader walks a file record by record and checks what the Writer promises (see Summary).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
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

enum class Compression { kNone, kZstd };

struct WriterOptions {
  std::string profile;
  // Uncompressed bytes of records after which a chunk is written (the reference writers use
  // 768 KiB to 4 MiB: large enough to compress well and keep the index small, small enough
  // that a reader seeking a time decompresses little). 0 = no chunks, no index.
  std::size_t chunk_size = 1024 * 1024;
  Compression compression = Compression::kZstd;
  int zstd_level = 3;  // the reference writer's default
};

class Writer {
 public:
  // Creates (truncates) the file and writes the magic and the Header. Throws std::runtime_error
  // naming the path if the file cannot be opened.
  explicit Writer(const std::string& path, const std::string& profile = "");
  Writer(const std::string& path, const WriterOptions& options);
  ~Writer();  // closes if not closed; errors are swallowed, call close() to see them
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids start at 1. An identical schema added twice gets its first id back. A schema and a
  // channel are written to the data section before the channel's first message (never, for a
  // channel without messages), and to the summary.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  // schema_id must come from add_schema (or be 0 for no schema); throws std::invalid_argument.
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  // channel_id must come from add_channel; throws std::invalid_argument otherwise. Throws
  // std::runtime_error "PATH: CAUSE" (errno's text, e.g. "No space left on device") when the
  // file does not take a chunk; so do flush() and close(). After such a failure the file is cut
  // back to the end of the last complete chunk (readable as an unfinished file), and every
  // later call throws the same error.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);
  // Ends the open chunk (writes it, with its message indexes) and hands every record written so
  // far to the operating system, so the file (still without its summary and footer) survives
  // this process dying. It does not sync to disk. Each call ends a chunk: call it at the end of
  // something, not on a timer faster than the chunks fill.
  void flush();
  // A Metadata record (a name and its key-value pairs) in the data section, between chunks (the
  // open chunk is written first), with its MetadataIndex in the summary. Throws as write() does.
  void write_metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  // An Attachment record (a file: its name, media type and bytes, with a log and a create time,
  // and the CRC-32 of the record's fields) in the data section, between chunks, with its
  // AttachmentIndex in the summary. Throws as write() does.
  void write_attachment(const std::string& name, const std::string& media_type,
                        std::uint64_t log_time_ns, std::uint64_t create_time_ns,
                        const std::uint8_t* data, std::size_t size);
  // Writes the open chunk, DataEnd, the summary section, the summary offsets, the Footer and
  // the closing magic. Idempotent. Throws std::runtime_error if the file cannot be written.
  void close();

  const std::string& path() const { return path_; }
  std::uint64_t message_count() const { return messages_; }
  std::uint64_t chunk_count() const { return chunk_indexes_.size(); }
  // Bytes the writer holds in memory for the open chunk (records, compressed copy, index).
  std::size_t buffered_bytes() const;

 private:
  struct ChunkIndexEntry {
    std::uint64_t start_time, end_time, offset, length;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length;
    std::string compression;
    std::uint64_t compressed_size, uncompressed_size;
  };
  void declare(std::uint16_t channel_id, std::vector<std::uint8_t>& to);
  void end_chunk();
  void put_file(const std::uint8_t* data, std::size_t size);  // to the file, data CRC updated
  void write_out();                                           // out_ -> file
  [[noreturn]] void fail(int error);
  void finish();  // close() without the fclose
  void require_open() const;

  std::string path_;
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  std::string failure_;              // the first write error; the file ends at boundary_
  std::vector<std::uint8_t> out_;    // whole records for the file, not yet handed to it
  std::uint64_t written_ = 0;        // bytes handed to the file
  std::uint64_t boundary_ = 0;       // end of the last complete chunk (or record group)
  std::uint32_t data_crc_ = 0;       // CRC-32 of those bytes
  std::uint32_t boundary_crc_ = 0;   // ... up to boundary_
  std::vector<SchemaInfo> schemas_;  // index = id - 1
  std::vector<ChannelInfo> channels_;
  std::vector<bool> schema_written_, channel_written_;
  std::vector<std::uint64_t> channel_counts_;
  std::uint64_t messages_ = 0;
  std::uint64_t start_time_ = 0;
  std::uint64_t end_time_ = 0;
  // The open chunk: its uncompressed records, per channel (log time, offset) of its messages,
  // its time range; and the buffer it is compressed into.
  std::vector<std::uint8_t> chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;
  bool chunk_has_messages_ = false;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::vector<std::uint8_t> compressed_;
  struct Zstd;
  std::unique_ptr<Zstd> zstd_;
  std::vector<ChunkIndexEntry> chunk_indexes_;
  struct RecordIndex {  // an Attachment's or a Metadata record's place, for the summary
    std::uint64_t offset = 0, length = 0;
    std::string name;
    std::uint64_t log_time = 0, create_time = 0, data_size = 0;  // attachments
    std::string media_type;                                      // attachments
  };
  std::vector<RecordIndex> attachment_indexes_, metadata_indexes_;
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

// A Metadata record as read.
struct MetadataRecord {
  std::string name;
  std::map<std::string, std::string> entries;
};
// An Attachment record as read (its CRC checked when non-zero).
struct AttachmentRecord {
  std::string name, media_type;
  std::uint64_t log_time_ns = 0, create_time_ns = 0;
  std::vector<std::uint8_t> data;
};

struct Summary {
  std::vector<MetadataRecord> metadata;        // in file order
  std::vector<AttachmentRecord> attachments;  // in file order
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
  // ReadOptions::tolerate_cut: the bytes of the record the file ends inside, not read (0: the
  // file ends at a record boundary).
  std::uint64_t cut_bytes = 0;
  bool has_data_end = false;
  bool statistics_match = false;      // a Statistics record was there and agreed (else it throws)
  bool data_crc_verified = false;     // DataEnd carried a non-zero CRC and it matched
  bool summary_crc_verified = false;  // the Footer carried a non-zero CRC and it matched
  // Chunks (none in an unchunked file). Every chunk is decompressed and its records read; a
  // chunk whose CRC, sizes or records are wrong throws.
  std::uint64_t chunks = 0;
  std::uint64_t messages_in_chunks = 0;
  std::uint64_t chunk_compressed_bytes = 0;                // their records fields as stored
  std::uint64_t chunk_uncompressed_bytes = 0;              // ... and uncompressed
  std::map<std::string, std::uint64_t> chunk_compression;  // chunks per compression ("": none)
  bool chunk_crcs_verified = false;  // there are chunks, every one had a non-zero CRC, all matched
  // There are chunks and each is followed by MessageIndex records that agree with its messages
  // (one per channel in it, each message's log time and offset). Indexes that disagree throw.
  bool message_indexes_match = false;
  // There are chunks and the summary has a ChunkIndex for every one, agreeing with the chunk
  // and its message indexes (offsets, lengths, compression, sizes, times). Disagreement throws.
  bool chunk_index_match = false;
};

using MessageCallback = std::function<void(const Message&)>;

// Walks the whole file and calls on_message (may be empty) for each Message in file order.
// Throws std::runtime_error naming the path and the offset on a malformed file: bad magic at
// either end, a record cut short or overrunning its length, a Message on an unknown channel, a
// Channel on an unknown schema, a redefined id, a record in the wrong section, a chunk that does
// not decompress to its size or CRC (or uses a compression other than zstd or none), message or
// chunk indexes that disagree with the chunks, Statistics that disagree with the counted
// messages, Footer offsets that do not point at the summary and its offsets, a CRC mismatch.
// Non-monotonic log times are reported in the Summary, not thrown: they are legal MCAP, just not
// what we record.
struct ReadOptions {
  // A file that ends inside a record of its data section (a writer killed in the middle of a
  // write) is read up to that record instead of thrown: Summary::cut_bytes says what was left.
  bool tolerate_cut = false;
};
Summary read_messages(const std::string& path, const MessageCallback& on_message,
                      const ReadOptions& options = {});
Summary read_summary(const std::string& path);

// What read_range did.
struct RangeRead {
  // true: through the summary's chunk index (a finished, chunked file); false: a scan of the
  // whole file (unchunked or unfinished).
  bool indexed = false;
  std::uint64_t chunks = 0;       // in the file (indexed reads)
  std::uint64_t chunks_read = 0;  // of those, read and decompressed: the ones overlapping
  std::map<std::uint16_t, ChannelInfo> channels;
  std::map<std::uint16_t, std::uint64_t> message_count;  // delivered, per channel
  std::uint64_t messages = 0;                            // delivered
};

// Calls on_message for each Message with start_ns <= log time <= end_ns. In a finished chunked
// file it seeks: the footer, the summary (its CRC checked), then only the chunks whose time
// range overlaps, each decompressed and its CRC checked, and in each the messages its
// MessageIndex records name in the range (each checked against the Message it points at).
// Messages come chunk by chunk in file order, in file order within a chunk. Any other file is
// scanned with read_messages. Throws as read_messages does.
RangeRead read_range(const std::string& path, std::uint64_t start_ns, std::uint64_t end_ns,
                     const MessageCallback& on_message);

}  // namespace uav::mcap
