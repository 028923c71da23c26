#include "uav/mcap.hpp"

#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace uav::mcap {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr char kLibrary[] = "uav-follow uav_mcap 2";
constexpr std::size_t kRecordHeader = 1 + 8;  // opcode + content length
constexpr std::size_t kFooterContent = 8 + 8 + 4;
constexpr std::size_t kFooterRecord = kRecordHeader + kFooterContent;
// Unchunked files: large enough to keep write calls rare, small enough that a crash loses little.
constexpr std::size_t kBufferLimit = 64 * 1024;
// As the reference writer: below 1 KiB zstd gains nothing, and a chunk that compresses by less
// than 2 % is stored uncompressed (compression "").
constexpr std::size_t kMinCompressionSize = 1024;
constexpr double kMinCompressionRatio = 1.02;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

std::string op_name(std::uint8_t op) {
  static const char* const names[] = {
      "opcode 0x00", "Header",        "Footer",          "Schema",
      "Channel",     "Message",       "Chunk",           "MessageIndex",
      "ChunkIndex",  "Attachment",    "AttachmentIndex", "Statistics",
      "Metadata",    "MetadataIndex", "SummaryOffset",   "DataEnd"};
  if (op <= kDataEnd) return names[op];
  char buf[16];
  std::snprintf(buf, sizeof buf, "opcode 0x%02X", op);
  return buf;
}

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

// --- encoding -------------------------------------------------------------------------------

using Bytes = std::vector<std::uint8_t>;

void put_uint(Bytes& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u16(Bytes& b, std::uint16_t v) { put_uint(b, v, 2); }
void put_u32(Bytes& b, std::uint32_t v) { put_uint(b, v, 4); }
void put_u64(Bytes& b, std::uint64_t v) { put_uint(b, v, 8); }

std::uint32_t checked_u32(std::size_t n, const char* what) {
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error(std::string("mcap: ") + what + " longer than 4 GiB");
  }
  return static_cast<std::uint32_t>(n);
}

void put_str(Bytes& b, const std::string& s) {
  put_u32(b, checked_u32(s.size(), "string"));
  b.insert(b.end(), s.begin(), s.end());
}

void put_string_map(Bytes& b, const std::map<std::string, std::string>& m) {
  std::size_t n = 0;
  for (const auto& [k, v] : m) n += 4 + k.size() + 4 + v.size();
  put_u32(b, checked_u32(n, "map"));
  for (const auto& [k, v] : m) {
    put_str(b, k);
    put_str(b, v);
  }
}

std::size_t begin_record(Bytes& b, std::uint8_t opcode) {
  b.push_back(opcode);
  const std::size_t length_at = b.size();
  put_u64(b, 0);  // patched by end_record
  return length_at;
}

void end_record(Bytes& b, std::size_t length_at) {
  const std::uint64_t length = b.size() - length_at - 8;
  for (int i = 0; i < 8; ++i) b[length_at + i] = static_cast<std::uint8_t>(length >> (8 * i));
}

void put_schema(Bytes& b, const SchemaInfo& s) {
  const std::size_t at = begin_record(b, kSchema);
  put_u16(b, s.id);
  put_str(b, s.name);
  put_str(b, s.encoding);
  put_str(b, s.data);
  end_record(b, at);
}

void put_channel(Bytes& b, const ChannelInfo& c) {
  const std::size_t at = begin_record(b, kChannel);
  put_u16(b, c.id);
  put_u16(b, c.schema_id);
  put_str(b, c.topic);
  put_str(b, c.message_encoding);
  put_string_map(b, c.metadata);
  end_record(b, at);
}

std::uint64_t get_uint(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

// --- decoding -------------------------------------------------------------------------------

// A malformed file; read_messages adds the path. A distinct type so that exceptions thrown by
// the caller's message callback pass through unchanged.
struct Malformed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string at_offset(const std::string& what, std::uint64_t offset) {
  return what + " at offset " + std::to_string(offset);
}

// Bounds-checked view of one record's content.
class Cursor {
 public:
  Cursor(const std::uint8_t* data, std::size_t size, std::string where)
      : data_(data), size_(size), where_(std::move(where)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(get_uint(take(1), 1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get_uint(take(2), 2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get_uint(take(4), 4)); }
  std::uint64_t u64() { return get_uint(take(8), 8); }
  std::string str() {
    const std::uint32_t n = u32();
    const auto* p = take(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  // A map's or array's u32 byte length must cover whole entries exactly.
  Cursor sub() {
    const std::uint32_t n = u32();
    return Cursor(take(n), n, where_);
  }
  // uint64 length-prefixed bytes.
  const std::uint8_t* bytes64(std::uint64_t* n) {
    *n = u64();
    if (*n > size_ - pos_) throw Malformed(where_ + " is too short for its fields");
    return take(static_cast<std::size_t>(*n));
  }
  bool done() const { return pos_ == size_; }
  const std::uint8_t* rest(std::size_t* n) {
    *n = size_ - pos_;
    return take(*n);
  }
  const std::string& where() const { return where_; }

 private:
  const std::uint8_t* take(std::size_t n) {
    if (n > size_ - pos_) throw Malformed(where_ + " is too short for its fields");
    const auto* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::string where_;
};

std::map<std::string, std::string> get_string_map(Cursor& c) {
  std::map<std::string, std::string> m;
  Cursor e = c.sub();
  while (!e.done()) {
    std::string k = e.str();
    m[std::move(k)] = e.str();
  }
  return m;
}

std::map<std::uint16_t, std::uint64_t> get_count_map(Cursor& c) {
  std::map<std::uint16_t, std::uint64_t> m;
  Cursor e = c.sub();
  while (!e.done()) {
    const std::uint16_t k = e.u16();
    m[k] = e.u64();
  }
  return m;
}

SchemaInfo get_schema(Cursor& c) {
  SchemaInfo s;
  s.id = c.u16();
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.str();  // u32 length + bytes, the same layout as a string
  return s;
}

ChannelInfo get_channel(Cursor& c) {
  ChannelInfo ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.str();
  ch.message_encoding = c.str();
  ch.metadata = get_string_map(c);
  return ch;
}

Message get_message(Cursor& c) {
  Message m;
  m.channel_id = c.u16();
  m.sequence = c.u32();
  m.log_time_ns = c.u64();
  m.publish_time_ns = c.u64();
  m.data = c.rest(&m.size);
  return m;
}

bool same(const SchemaInfo& a, const SchemaInfo& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}
bool same(const ChannelInfo& a, const ChannelInfo& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic &&
         a.message_encoding == b.message_encoding && a.metadata == b.metadata;
}

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

Statistics get_statistics(Cursor& c) {
  Statistics st;
  st.message_count = c.u64();
  st.schema_count = c.u16();
  st.channel_count = c.u32();
  st.attachment_count = c.u32();
  st.metadata_count = c.u32();
  st.chunk_count = c.u32();
  st.message_start_time = c.u64();
  st.message_end_time = c.u64();
  st.channel_message_counts = get_count_map(c);
  return st;
}

// Where a chunk and its message indexes are, as a ChunkIndex record says or as the data section
// shows them.
struct ChunkPlace {
  std::uint64_t start_time = 0, end_time = 0;
  std::uint64_t offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
  bool operator==(const ChunkPlace& o) const {
    return std::tie(start_time, end_time, offset, length, message_index_offsets,
                    message_index_length, compression, compressed_size, uncompressed_size) ==
           std::tie(o.start_time, o.end_time, o.offset, o.length, o.message_index_offsets,
                    o.message_index_length, o.compression, o.compressed_size, o.uncompressed_size);
  }
};

ChunkPlace get_chunk_index(Cursor& c) {
  ChunkPlace p;
  p.start_time = c.u64();
  p.end_time = c.u64();
  p.offset = c.u64();
  p.length = c.u64();
  p.message_index_offsets = get_count_map(c);
  p.message_index_length = c.u64();
  p.compression = c.str();
  p.compressed_size = c.u64();
  p.uncompressed_size = c.u64();
  return p;
}

std::string describe(const ChunkPlace& p) {
  return "start " + std::to_string(p.start_time) + ", end " + std::to_string(p.end_time) +
         ", offset " + std::to_string(p.offset) + ", length " + std::to_string(p.length) + ", " +
         std::to_string(p.message_index_offsets.size()) + " message indexes in " +
         std::to_string(p.message_index_length) + " bytes, compression \"" + p.compression +
         "\", " + std::to_string(p.compressed_size) + " of " + std::to_string(p.uncompressed_size) +
         " bytes";
}

// One Chunk record's fields; records points into the record.
struct ChunkHeader {
  std::uint64_t start_time = 0, end_time = 0, uncompressed_size = 0;
  std::uint32_t crc = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  const std::uint8_t* records = nullptr;
};

ChunkHeader get_chunk(Cursor& c) {
  ChunkHeader h;
  h.start_time = c.u64();
  h.end_time = c.u64();
  h.uncompressed_size = c.u64();
  h.crc = c.u32();
  h.compression = c.str();
  h.records = c.bytes64(&h.compressed_size);
  return h;  // fields added by a later minor version of the spec would follow: ignored
}

struct DCtxFree {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
using DCtx = std::unique_ptr<ZSTD_DCtx, DCtxFree>;

// The chunk's uncompressed records (in buf, or in the record itself when stored uncompressed),
// checked against its uncompressed_size and, when it has one, its CRC (*crc_checked).
const std::uint8_t* chunk_records(const ChunkHeader& h, Bytes& buf, DCtx& dctx,
                                  const std::string& where, bool* crc_checked) {
  const std::uint8_t* records = nullptr;
  if (h.compression.empty()) {
    if (h.compressed_size != h.uncompressed_size) {
      throw Malformed(where + " is uncompressed but holds " + std::to_string(h.compressed_size) +
                      " bytes, not its uncompressed_size " + std::to_string(h.uncompressed_size));
    }
    records = h.records;
  } else if (h.compression == "zstd") {
    if (h.uncompressed_size > (std::uint64_t{1} << 36)) {
      throw Malformed(where + " claims an uncompressed size of " +
                      std::to_string(h.uncompressed_size) + " bytes");
    }
    buf.resize(static_cast<std::size_t>(h.uncompressed_size));
    if (!dctx) dctx.reset(ZSTD_createDCtx());
    if (!dctx) throw std::bad_alloc();
    const std::size_t n = ZSTD_decompressDCtx(dctx.get(), buf.data(), buf.size(), h.records,
                                              static_cast<std::size_t>(h.compressed_size));
    if (ZSTD_isError(n)) {
      throw Malformed(where + " does not decompress: zstd: " + ZSTD_getErrorName(n));
    }
    if (n != h.uncompressed_size) {
      throw Malformed(where + " decompresses to " + std::to_string(n) + " bytes, not its " +
                      "uncompressed_size " + std::to_string(h.uncompressed_size));
    }
    records = buf.data();
  } else {
    throw Malformed(where + ": compression \"" + h.compression +
                    "\" is not supported by this reader (zstd or none)");
  }
  *crc_checked = false;
  if (h.crc != 0) {
    if (crc32(records, static_cast<std::size_t>(h.uncompressed_size)) != h.crc) {
      throw Malformed("chunk CRC mismatch: " + where);
    }
    *crc_checked = true;
  }
  return records;
}

// Calls visit(opcode, offset, content) for each record of a chunk's uncompressed records.
template <typename Visit>
void walk_chunk(const std::uint8_t* records, std::uint64_t size, const std::string& where,
                Visit&& visit) {
  std::uint64_t pos = 0;
  while (pos < size) {
    if (size - pos < kRecordHeader) {
      throw Malformed(where + ": its records end with " + std::to_string(size - pos) +
                      " bytes that cannot hold a record header");
    }
    const std::uint8_t op = records[pos];
    const std::uint64_t len = get_uint(records + pos + 1, 8);
    if (len > size - pos - kRecordHeader) {
      throw Malformed(where + ": its " + op_name(op) + " record at offset " + std::to_string(pos) +
                      " overruns the chunk");
    }
    visit(op, pos, records + pos + kRecordHeader, static_cast<std::size_t>(len));
    pos += kRecordHeader + len;
  }
}

// Sequential reads that keep the CRCs the DataEnd and Footer records are checked against.
class Source {
 public:
  explicit Source(const std::string& path) : in_(path, std::ios::binary) {
    if (!in_) throw Malformed("cannot open for reading");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  std::uint64_t size() const { return size_; }
  std::uint64_t pos() const { return pos_; }
  std::uint64_t left() const { return size_ - pos_; }
  std::uint32_t file_crc() const { return file_crc_; }
  std::uint32_t summary_crc() const { return summary_crc_; }
  void start_summary_crc() { summary_crc_on_ = true; }
  void stop_summary_crc() { summary_crc_on_ = false; }

  // The next n bytes (at most left()) without moving on: read() reads them again.
  const std::uint8_t* peek(std::size_t n) {
    peeked_.resize(n);
    if (n > 0 && !in_.read(reinterpret_cast<char*>(peeked_.data()), static_cast<std::streamsize>(n))) {
      throw Malformed(at_offset("read error", pos_));
    }
    in_.seekg(static_cast<std::streamoff>(pos_));
    return peeked_.data();
  }

  const std::uint8_t* read(std::size_t n) {
    buf_.resize(n);
    if (n > 0 && !in_.read(reinterpret_cast<char*>(buf_.data()), static_cast<std::streamsize>(n))) {
      throw Malformed(at_offset("read error", pos_));
    }
    pos_ += n;
    file_crc_ = crc32(buf_.data(), n, file_crc_);
    if (summary_crc_on_) summary_crc_ = crc32(buf_.data(), n, summary_crc_);
    return buf_.data();
  }

 private:
  std::ifstream in_;
  std::vector<std::uint8_t> peeked_;
  Bytes buf_;
  std::uint64_t size_ = 0;
  std::uint64_t pos_ = 0;
  std::uint32_t file_crc_ = 0;
  std::uint32_t summary_crc_ = 0;
  bool summary_crc_on_ = false;
};

void check_statistics(const Statistics& st, const Summary& s) {
  auto fail = [](const std::string& what, std::uint64_t said, std::uint64_t found) {
    throw Malformed("Statistics record says " + what + " " + std::to_string(said) +
                    " but the file holds " + std::to_string(found));
  };
  if (st.message_count != s.messages) fail("message_count", st.message_count, s.messages);
  if (st.schema_count != s.schemas.size()) fail("schema_count", st.schema_count, s.schemas.size());
  if (st.channel_count != s.channels.size()) {
    fail("channel_count", st.channel_count, s.channels.size());
  }
  if (st.chunk_count != s.chunks) fail("chunk_count", st.chunk_count, s.chunks);
  if (st.attachment_count != s.attachments.size()) {
    fail("attachment_count", st.attachment_count, s.attachments.size());
  }
  if (st.metadata_count != s.metadata.size()) {
    fail("metadata_count", st.metadata_count, s.metadata.size());
  }
  if (st.message_start_time != s.first_log_time) {
    fail("message_start_time", st.message_start_time, s.first_log_time);
  }
  if (st.message_end_time != s.last_log_time) {
    fail("message_end_time", st.message_end_time, s.last_log_time);
  }
  if (st.channel_message_counts.empty()) return;  // the spec's "not available"
  for (const auto& [id, counted] : s.message_count) {
    const auto it = st.channel_message_counts.find(id);
    const std::uint64_t said = it == st.channel_message_counts.end() ? 0 : it->second;
    if (said != counted) fail("channel " + std::to_string(id) + " count", said, counted);
  }
  for (const auto& [id, said] : st.channel_message_counts) {
    if (s.message_count.count(id) == 0 && said != 0) {
      fail("channel " + std::to_string(id) + " count", said, 0);
    }
  }
}

using IndexEntries = std::vector<std::pair<std::uint64_t, std::uint64_t>>;  // log time, offset

IndexEntries get_index_entries(Cursor& c) {
  IndexEntries entries;
  Cursor e = c.sub();
  while (!e.done()) {
    const std::uint64_t t = e.u64();
    entries.emplace_back(t, e.u64());
  }
  return entries;
}

// One pass over a file: the data section (chunks decompressed), then the summary, its offsets
// and the footer.
class FileReader {
 public:
  FileReader(const std::string& path, const MessageCallback& on_message,
             const ReadOptions& options = {})
      : src_(path), on_message_(on_message), options_(options) {}

  Summary run() {
    if (src_.size() < sizeof kMagic || std::memcmp(src_.read(sizeof kMagic), kMagic, 8) != 0) {
      throw Malformed("does not start with the MCAP magic");
    }
    while (true) {
      const std::uint64_t at = src_.pos();
      const std::uint32_t crc_before = src_.file_crc();
      if (src_.left() == 0) {
        // Stops at a record boundary without a Footer: an unfinished file, readable up to here.
        // The message indexes of its last chunk may be cut short: that chunk counts as
        // unindexed.
        if (!seen_header_) throw Malformed("ends after the magic, without a Header");
        end_index(true);
        finish_chunks();
        return s_;
      }
      if (options_.tolerate_cut && section_ == Section::kData && seen_header_ &&
          (src_.left() < kRecordHeader || get_uint(src_.peek(kRecordHeader) + 1, 8) >
                                              src_.left() - kRecordHeader)) {
        // A file cut in the middle of a record (a writer killed while it wrote): what comes
        // before the record is read, the record and what follows it left.
        s_.cut_bytes = src_.left();
        end_index(true);
        finish_chunks();
        return s_;
      }
      if (src_.left() < kRecordHeader) {
        throw Malformed(at_offset(
            "truncated: " + std::to_string(src_.left()) + " bytes cannot hold a record header",
            at));
      }
      const std::uint8_t* h = src_.read(kRecordHeader);
      const std::uint8_t op = h[0];
      const std::uint64_t len = get_uint(h + 1, 8);
      const std::string where = at_offset(op_name(op) + " record", at);
      if (len > src_.left()) {
        throw Malformed("truncated: " + where + " declares " + std::to_string(len) +
                        " content bytes but only " + std::to_string(src_.left()) + " remain");
      }
      if (!seen_header_ && op != kHeader) {
        throw Malformed("first record is not a Header: " + where);
      }
      if (seen_header_ && op == kHeader) throw Malformed("second Header: " + where);
      if (op != kMessageIndex) end_index(false);
      if (op == kFooter) {
        footer(len, where);
        return s_;
      }
      Cursor c(src_.read(static_cast<std::size_t>(len)), static_cast<std::size_t>(len), where);
      if (section_ != Section::kData && summary_record(op, at, len, c, where)) continue;
      record(op, c, at, len, where, crc_before);
    }
  }

 private:
  enum class Section { kData, kSummary, kSummaryOffsets };

  // The chunk just read, whose MessageIndex records follow it.
  struct Pending {
    std::size_t chunk = 0;  // index into chunks_
    std::map<std::uint16_t, IndexEntries> messages;
    std::set<std::uint16_t> indexed;
  };

  // Grouping and SummaryOffset bookkeeping; true if the record needs nothing more.
  bool summary_record(std::uint8_t op, std::uint64_t at, std::uint64_t len, Cursor& c,
                      const std::string& where) {
    if (op == kSummaryOffset) {
      if (section_ == Section::kSummary) offsets_at_ = at;
      section_ = Section::kSummaryOffsets;
      const std::uint64_t group = c.u8();
      const std::uint64_t start = c.u64();
      summary_offsets_.push_back({group, start, c.u64()});
      return true;
    }
    if (section_ == Section::kSummaryOffsets) throw Malformed(where + " after the summary offsets");
    // "All records in the summary section MUST be grouped by opcode."
    if (op != group_op_) {
      if (groups_.count(op) != 0) throw Malformed("summary not grouped by opcode: " + where);
      groups_[op] = {at, 0};
      group_op_ = op;
    }
    groups_[op].second += kRecordHeader + len;
    return false;
  }

  void schema(Cursor& c, const std::string& where) {
    const SchemaInfo schema = get_schema(c);
    if (schema.id == 0) return;  // invalid by the spec, to be ignored
    const auto [it, added] = s_.schemas.emplace(schema.id, schema);
    if (!added && !same(it->second, schema)) {
      throw Malformed("Schema " + std::to_string(schema.id) + " redefined differently: " + where);
    }
  }

  void channel(Cursor& c, const std::string& where) {
    const ChannelInfo ch = get_channel(c);
    if (ch.schema_id != 0 && s_.schemas.count(ch.schema_id) == 0) {
      throw Malformed(where + " (channel " + std::to_string(ch.id) + ") refers to unknown schema " +
                      std::to_string(ch.schema_id));
    }
    const auto [it, added] = s_.channels.emplace(ch.id, ch);
    if (!added && !same(it->second, ch)) {
      throw Malformed("Channel " + std::to_string(ch.id) + " redefined differently: " + where);
    }
    s_.message_count.emplace(ch.id, 0);
  }

  void record(std::uint8_t op, Cursor& c, std::uint64_t at, std::uint64_t len,
              const std::string& where, std::uint32_t crc_before) {
    const bool in_data = section_ == Section::kData;
    switch (op) {
      case kHeader:
        s_.profile = c.str();
        s_.library = c.str();
        seen_header_ = true;
        break;
      case kSchema:
        schema(c, where);
        break;
      case kChannel:
        channel(c, where);
        break;
      case kMessage:
        if (!in_data) throw Malformed(where + " in the summary section");
        message(c, at, 0, where);
        break;
      case kChunk:
        if (!in_data) throw Malformed(where + " in the summary section");
        chunk(c, at, len, where);
        break;
      case kMessageIndex:
        if (!in_data) throw Malformed(where + " in the summary section");
        message_index(c, at, len, where);
        break;
      case kDataEnd: {
        const std::uint32_t crc = c.u32();
        if (crc != 0) {
          if (crc != crc_before) throw Malformed("data section CRC mismatch (DataEnd record)");
          s_.data_crc_verified = true;
        }
        s_.has_data_end = true;
        section_ = Section::kSummary;
        summary_at_ = src_.pos();
        src_.start_summary_crc();
        break;
      }
      case kStatistics:
        if (in_data) throw Malformed(where + " in the data section");
        if (stats_) throw Malformed("second Statistics record: " + where);
        stats_ = get_statistics(c);
        break;
      case kChunkIndex:
        if (in_data) throw Malformed(where + " in the data section");
        chunk_indexes_.push_back(get_chunk_index(c));
        break;
      case kAttachment:
        if (!in_data) throw Malformed(where + " in the summary section");
        attachment(c, at, len, where);
        break;
      case kMetadata: {
        if (!in_data) throw Malformed(where + " in the summary section");
        MetadataRecord m;
        m.name = c.str();
        m.entries = get_string_map(c);
        s_.metadata.push_back(std::move(m));
        record_places_[at] = {kMetadata, len, s_.metadata.back().name};
        break;
      }
      case kAttachmentIndex:
      case kMetadataIndex: {
        if (in_data) throw Malformed(where + " in the data section");
        // Where the record is and what it is named: it must be one the data section has.
        const std::uint64_t offset = c.u64();
        const std::uint64_t length = c.u64();
        std::string name;
        if (op == kAttachmentIndex) {
          c.u64();  // log_time
          c.u64();  // create_time
          c.u64();  // data_size
        }
        name = c.str();
        const auto it = record_places_.find(offset);
        const std::uint8_t indexed = op == kAttachmentIndex ? kAttachment : kMetadata;
        if (it == record_places_.end() || std::get<0>(it->second) != indexed ||
            kRecordHeader + std::get<1>(it->second) != length || std::get<2>(it->second) != name) {
          throw Malformed(where + " (" + name + " at offset " + std::to_string(offset) +
                          ") points at no such " + op_name(indexed) + " record");
        }
        break;
      }
      case kSummaryOffset:
        if (in_data) throw Malformed(where + " in the data section");
        break;
      default:
        break;  // unknown or extension opcodes: skipped, as the spec asks of readers
    }
  }

  // An Attachment: its fields, and its CRC (of every field before it) checked when non-zero.
  void attachment(Cursor& c, std::uint64_t at, std::uint64_t len, const std::string& where) {
    AttachmentRecord a;
    a.log_time_ns = c.u64();
    a.create_time_ns = c.u64();
    a.name = c.str();
    a.media_type = c.str();
    std::uint64_t n = 0;
    const std::uint8_t* data = c.bytes64(&n);
    a.data.assign(data, data + n);
    const std::size_t fields = 8 + 8 + 4 + a.name.size() + 4 + a.media_type.size() + 8 + n;
    const std::uint32_t crc = c.u32();
    if (crc != 0 && crc != crc32(data + n - fields, fields)) {
      throw Malformed(where + " (" + a.name + "): attachment CRC mismatch");
    }
    record_places_[at] = {kAttachment, len, a.name};
    s_.attachments.push_back(std::move(a));
  }

  // chunk_at = 0: a Message in the data section at file offset `at`; else `at` is its offset in
  // the uncompressed records of the chunk at file offset chunk_at.
  Message message(Cursor& c, std::uint64_t at, std::uint64_t chunk_at, const std::string& where) {
    const Message m = get_message(c);
    const auto ch = s_.channels.find(m.channel_id);
    if (ch == s_.channels.end()) {
      throw Malformed(where + " is on unknown channel " + std::to_string(m.channel_id));
    }
    const auto [last, first_on_channel] = last_time_.emplace(m.channel_id, m.log_time_ns);
    if (!first_on_channel) {
      if (m.log_time_ns < last->second && s_.log_times_monotonic) {
        s_.log_times_monotonic = false;
        std::string place = at_offset("log time " + std::to_string(m.log_time_ns), at);
        if (chunk_at != 0) place += " in the chunk at offset " + std::to_string(chunk_at);
        s_.non_monotonic = "channel " + std::to_string(m.channel_id) + " (" + ch->second.topic +
                           "): " + place + " is earlier than the previous " +
                           std::to_string(last->second);
      }
      last->second = m.log_time_ns;
    }
    if (s_.messages == 0 || m.log_time_ns < s_.first_log_time) s_.first_log_time = m.log_time_ns;
    if (s_.messages == 0 || m.log_time_ns > s_.last_log_time) s_.last_log_time = m.log_time_ns;
    ++s_.messages;
    ++s_.message_count[m.channel_id];
    if (on_message_) on_message_(m);
    return m;
  }

  void chunk(Cursor& c, std::uint64_t at, std::uint64_t len, const std::string& where) {
    const ChunkHeader h = get_chunk(c);
    bool crc_checked = false;
    const std::uint8_t* records = chunk_records(h, records_, dctx_, where, &crc_checked);
    ++s_.chunks;
    if (!crc_checked) ++chunks_without_crc_;
    s_.chunk_compressed_bytes += h.compressed_size;
    s_.chunk_uncompressed_bytes += h.uncompressed_size;
    ++s_.chunk_compression[h.compression];

    Pending p;
    p.chunk = chunks_.size();
    std::uint64_t first = 0, last = 0, n = 0;
    walk_chunk(
        records, h.uncompressed_size, where,
        [&](std::uint8_t op, std::uint64_t offset, const std::uint8_t* content, std::size_t size) {
          const std::string inner = op_name(op) + " record at offset " + std::to_string(offset) +
                                    " in the chunk at offset " + std::to_string(at);
          Cursor r(content, size, inner);
          switch (op) {
            case kSchema:
              schema(r, inner);
              break;
            case kChannel:
              channel(r, inner);
              break;
            case kMessage: {
              const Message m = message(r, offset, at, inner);
              p.messages[m.channel_id].emplace_back(m.log_time_ns, offset);
              if (n == 0 || m.log_time_ns < first) first = m.log_time_ns;
              if (n == 0 || m.log_time_ns > last) last = m.log_time_ns;
              ++n;
              break;
            }
            case kHeader:
            case kFooter:
            case kChunk:
            case kMessageIndex:
            case kChunkIndex:
            case kAttachment:
            case kAttachmentIndex:
            case kStatistics:
            case kMetadata:
            case kMetadataIndex:
            case kSummaryOffset:
            case kDataEnd:
              throw Malformed(inner +
                              ": a chunk holds only Schema, Channel and Message "
                              "records");
            default:
              break;  // an extension: skipped
          }
        });
    s_.messages_in_chunks += n;
    if (h.start_time != first || h.end_time != last) {
      throw Malformed(where + " says its messages span " + std::to_string(h.start_time) + " to " +
                      std::to_string(h.end_time) + " but they span " + std::to_string(first) +
                      " to " + std::to_string(last));
    }
    ChunkPlace place;
    place.start_time = h.start_time;
    place.end_time = h.end_time;
    place.offset = at;
    place.length = kRecordHeader + len;
    place.compression = h.compression;
    place.compressed_size = h.compressed_size;
    place.uncompressed_size = h.uncompressed_size;
    chunks_.push_back(std::move(place));
    for (auto& [channel, entries] : p.messages) std::sort(entries.begin(), entries.end());
    pending_ = std::move(p);
  }

  void message_index(Cursor& c, std::uint64_t at, std::uint64_t len, const std::string& where) {
    if (!pending_) throw Malformed(where + " does not follow a Chunk record");
    ChunkPlace& place = chunks_[pending_->chunk];
    const std::uint16_t channel = c.u16();
    IndexEntries entries = get_index_entries(c);
    std::sort(entries.begin(), entries.end());
    const std::string chunk = "the chunk at offset " + std::to_string(place.offset);
    const auto it = pending_->messages.find(channel);
    if (it == pending_->messages.end()) {
      throw Malformed(where + " indexes channel " + std::to_string(channel) +
                      ", which has no messages in " + chunk);
    }
    if (!pending_->indexed.insert(channel).second) {
      throw Malformed(where + " is a second MessageIndex for channel " + std::to_string(channel) +
                      " after " + chunk);
    }
    if (entries != it->second) {
      throw Malformed(where + " for channel " + std::to_string(channel) +
                      " does not match the messages of " + chunk + " (" +
                      std::to_string(entries.size()) + " entries for " +
                      std::to_string(it->second.size()) + " messages)");
    }
    place.message_index_offsets[channel] = at;
    place.message_index_length += kRecordHeader + len;
  }

  // The records after a chunk that are not its message indexes: the index is complete (every
  // channel of the chunk has one), or absent. at_end = true at the end of an unfinished file,
  // whose last indexes may have been cut short: then an incomplete index makes the chunk count
  // as unindexed instead of malformed.
  void end_index(bool at_end) {
    if (!pending_) return;
    Pending p = std::move(*pending_);
    pending_.reset();
    if (p.messages.empty()) return;  // nothing to index
    if (p.indexed.empty() || (at_end && p.indexed.size() != p.messages.size())) {
      ++chunks_without_index_;
      return;
    }
    for (const auto& [channel, entries] : p.messages) {
      if (p.indexed.count(channel) == 0) {
        throw Malformed("no MessageIndex for channel " + std::to_string(channel) +
                        " after the chunk at offset " + std::to_string(chunks_[p.chunk].offset));
      }
    }
  }

  void finish_chunks() {
    s_.chunk_crcs_verified = s_.chunks > 0 && chunks_without_crc_ == 0;
    s_.message_indexes_match = s_.chunks > 0 && chunks_without_index_ == 0;
  }

  void footer(std::uint64_t len, const std::string& where) {
    if (section_ == Section::kData) throw Malformed("Footer without a DataEnd before it: " + where);
    if (len < kFooterContent) throw Malformed(where + " is too short for its fields");
    // The summary CRC covers the footer up to, not including, its own CRC field.
    Cursor c(src_.read(16), 16, where);
    src_.stop_summary_crc();
    const std::uint64_t summary_start = c.u64();
    const std::uint64_t summary_offset_start = c.u64();
    const auto summary_crc = static_cast<std::uint32_t>(get_uint(src_.read(4), 4));
    src_.read(static_cast<std::size_t>(len - kFooterContent));

    const std::uint64_t expected_start = groups_.empty() ? 0 : summary_at_;
    if (summary_start != expected_start) {
      throw Malformed("Footer summary_start " + std::to_string(summary_start) +
                      " does not point at the summary section (" + std::to_string(expected_start) +
                      ")");
    }
    if (summary_offset_start != offsets_at_) {
      throw Malformed("Footer summary_offset_start " + std::to_string(summary_offset_start) +
                      " does not point at the summary offsets (" + std::to_string(offsets_at_) +
                      ")");
    }
    for (const auto& [group, start, length] : summary_offsets_) {
      const auto it = groups_.find(static_cast<std::uint8_t>(group));
      if (it == groups_.end() || it->second != std::make_pair(start, length)) {
        throw Malformed("SummaryOffset for " + op_name(static_cast<std::uint8_t>(group)) +
                        " (start " + std::to_string(start) + ", length " + std::to_string(length) +
                        ") does not match the summary section");
      }
    }
    if (summary_crc != 0) {
      if (summary_crc != src_.summary_crc()) throw Malformed("summary CRC mismatch");
      s_.summary_crc_verified = true;
    }
    if (src_.left() != sizeof kMagic || std::memcmp(src_.read(8), kMagic, 8) != 0) {
      throw Malformed("Footer is not followed by exactly the closing MCAP magic");
    }
    if (!chunk_indexes_.empty()) {
      // "A Chunk Index record exists for every Chunk in the file", in the order of the chunks.
      if (chunk_indexes_.size() != chunks_.size()) {
        throw Malformed("the summary has " + std::to_string(chunk_indexes_.size()) +
                        " ChunkIndex records for " + std::to_string(chunks_.size()) + " chunks");
      }
      for (std::size_t i = 0; i < chunks_.size(); ++i) {
        if (!(chunk_indexes_[i] == chunks_[i])) {
          throw Malformed("ChunkIndex " + std::to_string(i) + " (" + describe(chunk_indexes_[i]) +
                          ") does not match the chunk in the file (" + describe(chunks_[i]) + ")");
        }
      }
      s_.chunk_index_match = true;
    }
    finish_chunks();
    if (stats_) {
      check_statistics(*stats_, s_);
      s_.statistics_match = true;
    }
    s_.has_footer = true;
  }

  Source src_;
  const MessageCallback& on_message_;
  ReadOptions options_;
  Summary s_;
  Section section_ = Section::kData;
  bool seen_header_ = false;
  std::uint64_t summary_at_ = 0;  // first byte after DataEnd
  std::map<std::uint16_t, std::uint64_t> last_time_;
  // Summary groups by opcode: start offset and total length.
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups_;
  std::uint8_t group_op_ = 0;
  std::uint64_t offsets_at_ = 0;
  std::vector<std::array<std::uint64_t, 3>> summary_offsets_;  // opcode, start, length
  std::optional<Statistics> stats_;
  // The Attachment and Metadata records of the data section by offset: opcode, length, name.
  std::map<std::uint64_t, std::tuple<std::uint8_t, std::uint64_t, std::string>> record_places_;
  // Chunks: as found in the data section, and as the summary's ChunkIndex records say.
  std::vector<ChunkPlace> chunks_;
  std::vector<ChunkPlace> chunk_indexes_;
  std::optional<Pending> pending_;
  std::uint64_t chunks_without_crc_ = 0;
  std::uint64_t chunks_without_index_ = 0;
  Bytes records_;  // the current chunk, decompressed
  DCtx dctx_;
};

// read_range on a finished, chunked file: footer, summary, then the chunks of the range.
class IndexedReader {
 public:
  explicit IndexedReader(const std::string& path) : in_(path, std::ios::binary) {
    if (!in_) throw Malformed("cannot open for reading");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
  }

  // false: no footer or no chunk index, so nothing to seek by (the caller scans instead).
  bool open() {
    if (size_ < 2 * sizeof kMagic + kRecordHeader + kFooterRecord) return false;
    const std::uint64_t footer_at = size_ - sizeof kMagic - kFooterRecord;
    const Bytes tail = read(footer_at, kFooterRecord + sizeof kMagic);
    if (std::memcmp(tail.data() + kFooterRecord, kMagic, 8) != 0 || tail[0] != kFooter ||
        get_uint(tail.data() + 1, 8) != kFooterContent) {
      return false;  // unfinished, or a footer with fields of a later version: scan it
    }
    const std::uint64_t summary_start = get_uint(tail.data() + 9, 8);
    const std::uint64_t summary_offset_start = get_uint(tail.data() + 17, 8);
    const auto summary_crc = static_cast<std::uint32_t>(get_uint(tail.data() + 25, 4));
    if (summary_start == 0) return false;
    if (summary_start < sizeof kMagic || summary_start > footer_at ||
        (summary_offset_start != 0 &&
         (summary_offset_start < summary_start || summary_offset_start > footer_at))) {
      throw Malformed("Footer offsets (summary_start " + std::to_string(summary_start) +
                      ", summary_offset_start " + std::to_string(summary_offset_start) +
                      ") point outside the file");
    }
    // From summary_start through the footer's summary_offset_start field.
    const Bytes summary = read(summary_start, footer_at + kRecordHeader + 16 - summary_start);
    if (summary_crc != 0 && crc32(summary.data(), summary.size()) != summary_crc) {
      throw Malformed("summary CRC mismatch");
    }
    const std::uint64_t records_end =
        (summary_offset_start != 0 ? summary_offset_start : footer_at) - summary_start;
    std::uint64_t pos = 0;
    while (pos < records_end) {
      if (records_end - pos < kRecordHeader) throw Malformed("summary section cut short");
      const std::uint8_t op = summary[pos];
      const std::uint64_t len = get_uint(summary.data() + pos + 1, 8);
      const std::string where = at_offset(op_name(op) + " record", summary_start + pos);
      if (len > records_end - pos - kRecordHeader) throw Malformed(where + " overruns the summary");
      Cursor c(summary.data() + pos + kRecordHeader, static_cast<std::size_t>(len), where);
      if (op == kChannel) {
        const ChannelInfo ch = get_channel(c);
        out_.channels[ch.id] = ch;
      } else if (op == kChunkIndex) {
        chunk_indexes_.push_back(get_chunk_index(c));
      }
      pos += kRecordHeader + len;
    }
    if (chunk_indexes_.empty()) return false;
    for (const ChunkPlace& p : chunk_indexes_) {
      if (p.offset > size_ || p.length > size_ - p.offset ||
          p.message_index_length > size_ - p.offset - p.length) {
        throw Malformed("ChunkIndex (" + describe(p) + ") points outside the file");
      }
    }
    return true;
  }

  RangeRead run(std::uint64_t start_ns, std::uint64_t end_ns, const MessageCallback& on_message) {
    out_.indexed = true;
    out_.chunks = chunk_indexes_.size();
    for (const auto& [id, ch] : out_.channels) out_.message_count.emplace(id, 0);
    for (const ChunkPlace& p : chunk_indexes_) {
      if (p.end_time < start_ns || p.start_time > end_ns) continue;
      read_chunk(p, start_ns, end_ns, on_message);
    }
    return out_;
  }

 private:
  Bytes read(std::uint64_t offset, std::uint64_t n) {
    Bytes b(static_cast<std::size_t>(n));
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(offset));
    if (n > 0 && !in_.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(n))) {
      throw Malformed(at_offset("read error", offset));
    }
    return b;
  }

  void deliver(const Message& m, const std::string& where, const MessageCallback& on_message) {
    if (out_.channels.count(m.channel_id) == 0) {
      throw Malformed(where + " is on channel " + std::to_string(m.channel_id) +
                      ", which the summary does not have");
    }
    ++out_.messages;
    ++out_.message_count[m.channel_id];
    if (on_message) on_message(m);
  }

  void read_chunk(const ChunkPlace& p, std::uint64_t start_ns, std::uint64_t end_ns,
                  const MessageCallback& on_message) {
    const std::string where = at_offset("Chunk record", p.offset);
    const Bytes record = read(p.offset, p.length);
    if (record.size() < kRecordHeader || record[0] != kChunk ||
        get_uint(record.data() + 1, 8) != p.length - kRecordHeader) {
      throw Malformed("ChunkIndex (" + describe(p) + ") does not point at a Chunk record");
    }
    Cursor c(record.data() + kRecordHeader, record.size() - kRecordHeader, where);
    const ChunkHeader h = get_chunk(c);
    if (h.compression != p.compression || h.compressed_size != p.compressed_size ||
        h.uncompressed_size != p.uncompressed_size || h.start_time != p.start_time ||
        h.end_time != p.end_time) {
      throw Malformed("ChunkIndex (" + describe(p) + ") does not match " + where);
    }
    bool crc_checked = false;
    const std::uint8_t* records = chunk_records(h, records_, dctx_, where, &crc_checked);
    ++out_.chunks_read;

    if (p.message_index_offsets.empty()) {
      // No message index: every record of the chunk, in order.
      walk_chunk(records, h.uncompressed_size, where,
                 [&](std::uint8_t op, std::uint64_t offset, const std::uint8_t* content,
                     std::size_t size) {
                   if (op != kMessage) return;
                   const std::string inner = at_offset("Message record", offset) + " in " + where;
                   Cursor r(content, size, inner);
                   const Message m = get_message(r);
                   if (m.log_time_ns >= start_ns && m.log_time_ns <= end_ns) {
                     deliver(m, inner, on_message);
                   }
                 });
      return;
    }
    // Through the message indexes: the offsets of the messages in the range, in file order.
    const std::uint64_t index_at = p.offset + p.length;
    const Bytes index = read(index_at, p.message_index_length);
    std::vector<std::tuple<std::uint64_t, std::uint16_t, std::uint64_t>> wanted;  // offset, ch, t
    for (const auto& [channel, offset] : p.message_index_offsets) {
      const std::string iw = at_offset("MessageIndex record", offset);
      if (offset < index_at || offset - index_at + kRecordHeader > index.size() ||
          index[offset - index_at] != kMessageIndex) {
        throw Malformed("ChunkIndex (" + describe(p) + ") names no MessageIndex record at " +
                        std::to_string(offset) + " for channel " + std::to_string(channel));
      }
      const std::size_t rel = static_cast<std::size_t>(offset - index_at);
      const std::uint64_t len = get_uint(index.data() + rel + 1, 8);
      if (len > index.size() - rel - kRecordHeader)
        throw Malformed(iw + " overruns its chunk's indexes");
      Cursor c2(index.data() + rel + kRecordHeader, static_cast<std::size_t>(len), iw);
      if (c2.u16() != channel) {
        throw Malformed(iw + " is not for channel " + std::to_string(channel) +
                        " as the ChunkIndex says");
      }
      for (const auto& [t, at] : get_index_entries(c2)) {
        if (t >= start_ns && t <= end_ns) wanted.emplace_back(at, channel, t);
      }
    }
    std::sort(wanted.begin(), wanted.end());
    for (const auto& [at, channel, t] : wanted) {
      const std::string inner = at_offset("Message record", at) + " in " + where;
      if (at > h.uncompressed_size || h.uncompressed_size - at < kRecordHeader ||
          records[at] != kMessage) {
        throw Malformed("the MessageIndex of channel " + std::to_string(channel) +
                        " points at offset " + std::to_string(at) + " of " + where +
                        ", where no Message record starts");
      }
      const std::uint64_t len = get_uint(records + at + 1, 8);
      if (len > h.uncompressed_size - at - kRecordHeader)
        throw Malformed(inner + " overruns the chunk");
      Cursor r(records + at + kRecordHeader, static_cast<std::size_t>(len), inner);
      const Message m = get_message(r);
      if (m.channel_id != channel || m.log_time_ns != t) {
        throw Malformed("the MessageIndex of channel " + std::to_string(channel) +
                        " says log time " + std::to_string(t) + " for " + inner +
                        ", which is on channel " + std::to_string(m.channel_id) + " at " +
                        std::to_string(m.log_time_ns));
      }
      deliver(m, inner, on_message);
    }
  }

  std::ifstream in_;
  std::uint64_t size_ = 0;
  std::vector<ChunkPlace> chunk_indexes_;
  RangeRead out_;
  Bytes records_;
  DCtx dctx_;
};

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = kCrcTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

// --- Writer ---------------------------------------------------------------------------------

struct Writer::Zstd {
  ZSTD_CCtx* ctx = ZSTD_createCCtx();
  ~Zstd() { ZSTD_freeCCtx(ctx); }
};

namespace {
WriterOptions with_profile(const std::string& profile) {
  WriterOptions o;
  o.profile = profile;
  return o;
}
}  // namespace

Writer::Writer(const std::string& path, const std::string& profile)
    : Writer(path, with_profile(profile)) {}

Writer::Writer(const std::string& path, const WriterOptions& options)
    : path_(path), options_(options) {
  if (options_.chunk_size > 0) {
    // A chunk ends at the message that fills it: room for that message without doubling.
    chunk_.reserve(options_.chunk_size + options_.chunk_size / 8);
    if (options_.compression == Compression::kZstd) {
      zstd_ = std::make_unique<Zstd>();
      if (zstd_->ctx == nullptr) throw std::bad_alloc();
    }
  }
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("mcap: cannot open " + path + " for writing: " + std::strerror(errno));
  }
  // Our own buffers hold whole records; unbuffered stdio then hands the file whole records only.
  std::setvbuf(file_, nullptr, _IONBF, 0);
  out_.reserve(kBufferLimit + 1024);
  out_.insert(out_.end(), std::begin(kMagic), std::end(kMagic));
  const std::size_t at = begin_record(out_, kHeader);
  put_str(out_, options_.profile);
  put_str(out_, kLibrary);
  end_record(out_, at);
  flush();
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; callers who care call close() themselves.
  }
}

std::size_t Writer::buffered_bytes() const {
  std::size_t n = chunk_.capacity() + compressed_.capacity() + out_.capacity();
  for (const auto& [channel, entries] : chunk_messages_) {
    n += entries.capacity() * sizeof(entries[0]);
  }
  return n;
}

void Writer::fail(int error) {
  // "PATH: CAUSE", as every file the recorder writes: "run.mcap: No space left on device".
  failure_ = path_ + ": " + (error != 0 ? std::strerror(error) : "write failed");
  // A short write left part of a record: cut the file back to the end of the last complete
  // chunk, so it reads as an unfinished recording rather than a truncated one. Nothing is
  // written after this: the counts of the summary would not match the file.
  if (::ftruncate(::fileno(file_), static_cast<off_t>(boundary_)) == 0) {
    written_ = boundary_;
    data_crc_ = boundary_crc_;
  }
  throw std::runtime_error(failure_);
}

void Writer::put_file(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return;
  errno = 0;
  if (std::fwrite(data, 1, size, file_) != size) fail(errno);
  data_crc_ = crc32(data, size, data_crc_);
  written_ += size;
}

void Writer::write_out() {
  put_file(out_.data(), out_.size());
  out_.clear();
  boundary_ = written_;
  boundary_crc_ = data_crc_;
}

void Writer::require_open() const {
  if (!failure_.empty()) throw std::runtime_error(failure_);
  if (file_ == nullptr) throw std::logic_error("mcap: " + path_ + " is already closed");
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  require_open();
  for (const SchemaInfo& s : schemas_) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("mcap: too many schemas for " + path_);
  }
  schemas_.push_back({static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data});
  schema_written_.push_back(false);
  return schemas_.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  require_open();
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("mcap: unknown schema id " + std::to_string(schema_id) +
                                " for channel " + topic);
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("mcap: too many channels for " + path_);
  }
  channels_.push_back({static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic,
                       message_encoding, metadata});
  channel_written_.push_back(false);
  channel_counts_.push_back(0);
  return channels_.back().id;
}

// As the reference writer: a channel's Schema (once per file) and Channel go right before its
// first message, inside the chunk when chunked, so every chunk read from the start finds them.
void Writer::declare(std::uint16_t channel_id, Bytes& to) {
  if (channel_written_[channel_id - 1]) return;
  const ChannelInfo& c = channels_[channel_id - 1];
  if (c.schema_id != 0 && !schema_written_[c.schema_id - 1]) {
    put_schema(to, schemas_[c.schema_id - 1]);
    schema_written_[c.schema_id - 1] = true;
  }
  put_channel(to, c);
  channel_written_[channel_id - 1] = true;
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size) {
  require_open();
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("mcap: unknown channel id " + std::to_string(channel_id));
  }
  const bool chunked = options_.chunk_size > 0;
  Bytes& to = chunked ? chunk_ : out_;
  declare(channel_id, to);
  const std::uint64_t offset = to.size();
  const std::size_t at = begin_record(to, kMessage);
  put_u16(to, channel_id);
  put_u32(to, sequence);
  put_u64(to, log_time_ns);
  put_u64(to, publish_time_ns);
  if (size > 0) to.insert(to.end(), data, data + size);
  end_record(to, at);

  if (messages_ == 0 || log_time_ns < start_time_) start_time_ = log_time_ns;
  if (messages_ == 0 || log_time_ns > end_time_) end_time_ = log_time_ns;
  ++messages_;
  ++channel_counts_[channel_id - 1];
  if (!chunked) {
    if (out_.size() >= kBufferLimit) write_out();
    return;
  }
  chunk_messages_[channel_id].emplace_back(log_time_ns, offset);
  if (!chunk_has_messages_ || log_time_ns < chunk_start_) chunk_start_ = log_time_ns;
  if (!chunk_has_messages_ || log_time_ns > chunk_end_) chunk_end_ = log_time_ns;
  chunk_has_messages_ = true;
  if (chunk_.size() >= options_.chunk_size) end_chunk();
}

void Writer::end_chunk() {
  if (chunk_.empty()) return;
  write_out();  // whatever precedes the chunk
  const std::uint64_t uncompressed = chunk_.size();
  const std::uint32_t crc = crc32(chunk_.data(), chunk_.size());
  std::string compression;
  const std::uint8_t* records = chunk_.data();
  std::uint64_t stored = uncompressed;
  if (zstd_ && uncompressed >= kMinCompressionSize) {
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compressCCtx(zstd_->ctx, compressed_.data(), compressed_.size(),
                                            chunk_.data(), chunk_.size(), options_.zstd_level);
    if (ZSTD_isError(n)) {
      throw std::runtime_error("mcap: " + path_ + ": zstd: " + ZSTD_getErrorName(n));
    }
    if (static_cast<double>(uncompressed) / static_cast<double>(n) >= kMinCompressionRatio) {
      compression = "zstd";
      records = compressed_.data();
      stored = n;
    }
  }
  ChunkIndexEntry e;
  e.start_time = chunk_has_messages_ ? chunk_start_ : 0;
  e.end_time = chunk_has_messages_ ? chunk_end_ : 0;
  e.offset = written_;
  e.compression = compression;
  e.compressed_size = stored;
  e.uncompressed_size = uncompressed;
  // The Chunk record's fields, then its records straight from the chunk or compressed buffer.
  Bytes head;
  head.push_back(kChunk);
  put_u64(head, 8 + 8 + 8 + 4 + 4 + compression.size() + 8 + stored);
  put_u64(head, e.start_time);
  put_u64(head, e.end_time);
  put_u64(head, uncompressed);
  put_u32(head, crc);
  put_str(head, compression);
  put_u64(head, stored);
  put_file(head.data(), head.size());
  put_file(records, static_cast<std::size_t>(stored));
  e.length = written_ - e.offset;
  // One MessageIndex per channel with messages in the chunk, in channel order.
  for (auto& [channel, entries] : chunk_messages_) {
    if (entries.empty()) continue;
    e.message_index_offsets[channel] = written_ + out_.size();
    const std::size_t at = begin_record(out_, kMessageIndex);
    put_u16(out_, channel);
    put_u32(out_, checked_u32(entries.size() * 16, "message index"));
    for (const auto& [t, offset] : entries) {
      put_u64(out_, t);
      put_u64(out_, offset);
    }
    end_record(out_, at);
    entries.clear();  // keeps its capacity for the next chunk
  }
  e.message_index_length = out_.size();
  write_out();
  chunk_indexes_.push_back(std::move(e));
  chunk_.clear();
  chunk_has_messages_ = false;
}

void Writer::write_metadata(const std::string& name,
                            const std::map<std::string, std::string>& entries) {
  require_open();
  end_chunk();
  write_out();
  RecordIndex index;
  index.offset = written_;
  index.name = name;
  const std::size_t at = begin_record(out_, kMetadata);
  put_str(out_, name);
  put_string_map(out_, entries);
  end_record(out_, at);
  index.length = out_.size();
  write_out();
  metadata_indexes_.push_back(std::move(index));
}

void Writer::write_attachment(const std::string& name, const std::string& media_type,
                              std::uint64_t log_time_ns, std::uint64_t create_time_ns,
                              const std::uint8_t* data, std::size_t size) {
  require_open();
  end_chunk();
  write_out();
  RecordIndex index;
  index.offset = written_;
  index.name = name;
  index.media_type = media_type;
  index.log_time = log_time_ns;
  index.create_time = create_time_ns;
  index.data_size = size;
  const std::size_t at = begin_record(out_, kAttachment);
  const std::size_t fields = out_.size();
  put_u64(out_, log_time_ns);
  put_u64(out_, create_time_ns);
  put_str(out_, name);
  put_str(out_, media_type);
  put_u64(out_, size);
  out_.insert(out_.end(), data, data + size);
  // "CRC-32 checksum of preceding fields in the record."
  put_u32(out_, crc32(out_.data() + fields, out_.size() - fields));
  end_record(out_, at);
  index.length = out_.size();
  write_out();
  attachment_indexes_.push_back(std::move(index));
}

void Writer::flush() {
  require_open();
  end_chunk();
  write_out();
  if (std::fflush(file_) != 0) fail(errno);
}

void Writer::close() {
  if (file_ == nullptr) return;
  if (!failure_.empty()) {
    // The file ends at its last complete chunk, without a summary: say why once more.
    std::fclose(std::exchange(file_, nullptr));
    throw std::runtime_error(failure_);
  }
  try {
    finish();
  } catch (...) {
    // Leave nothing half open: a failed close must not be retried by the destructor.
    std::fclose(std::exchange(file_, nullptr));
    throw;
  }
  std::FILE* f = std::exchange(file_, nullptr);
  if (std::fclose(f) != 0) {
    throw std::runtime_error("mcap: closing " + path_ + " failed: " + std::strerror(errno));
  }
}

void Writer::finish() {
  end_chunk();
  write_out();
  const std::size_t data_end = begin_record(out_, kDataEnd);
  put_u32(out_, data_crc_);  // everything from the leading magic up to this record
  end_record(out_, data_end);
  write_out();

  // The summary goes to the buffer as a whole so its CRC and group offsets come from one place.
  const std::uint64_t summary_start = written_;
  auto here = [&] { return written_ + out_.size(); };
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, std::uint64_t start) {
    if (here() > start) groups.push_back({opcode, start, here() - start});
  };
  // In the reference writer's order: Schema, Channel, Statistics, ChunkIndex.
  std::uint64_t start = here();
  for (const SchemaInfo& s : schemas_) put_schema(out_, s);
  group(kSchema, start);
  start = here();
  for (const ChannelInfo& c : channels_) put_channel(out_, c);
  group(kChannel, start);
  start = here();
  const std::size_t stats = begin_record(out_, kStatistics);
  put_u64(out_, messages_);
  put_u16(out_, static_cast<std::uint16_t>(schemas_.size()));
  put_u32(out_, static_cast<std::uint32_t>(channels_.size()));
  put_u32(out_, checked_u32(attachment_indexes_.size(), "attachment count"));
  put_u32(out_, checked_u32(metadata_indexes_.size(), "metadata count"));
  put_u32(out_, checked_u32(chunk_indexes_.size(), "chunk count"));
  put_u64(out_, start_time_);
  put_u64(out_, end_time_);
  put_u32(out_, static_cast<std::uint32_t>(channels_.size() * (2 + 8)));
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    put_u16(out_, channels_[i].id);
    put_u64(out_, channel_counts_[i]);
  }
  end_record(out_, stats);
  group(kStatistics, start);
  start = here();
  for (const ChunkIndexEntry& e : chunk_indexes_) {
    const std::size_t at = begin_record(out_, kChunkIndex);
    put_u64(out_, e.start_time);
    put_u64(out_, e.end_time);
    put_u64(out_, e.offset);
    put_u64(out_, e.length);
    put_u32(out_, static_cast<std::uint32_t>(e.message_index_offsets.size() * (2 + 8)));
    for (const auto& [channel, offset] : e.message_index_offsets) {
      put_u16(out_, channel);
      put_u64(out_, offset);
    }
    put_u64(out_, e.message_index_length);
    put_str(out_, e.compression);
    put_u64(out_, e.compressed_size);
    put_u64(out_, e.uncompressed_size);
    end_record(out_, at);
  }
  group(kChunkIndex, start);
  start = here();
  for (const RecordIndex& a : attachment_indexes_) {
    const std::size_t at = begin_record(out_, kAttachmentIndex);
    put_u64(out_, a.offset);
    put_u64(out_, a.length);
    put_u64(out_, a.log_time);
    put_u64(out_, a.create_time);
    put_u64(out_, a.data_size);
    put_str(out_, a.name);
    put_str(out_, a.media_type);
    end_record(out_, at);
  }
  group(kAttachmentIndex, start);
  start = here();
  for (const RecordIndex& m : metadata_indexes_) {
    const std::size_t at = begin_record(out_, kMetadataIndex);
    put_u64(out_, m.offset);
    put_u64(out_, m.length);
    put_str(out_, m.name);
    end_record(out_, at);
  }
  group(kMetadataIndex, start);

  const std::uint64_t summary_offset_start = here();
  for (const Group& g : groups) {
    const std::size_t at = begin_record(out_, kSummaryOffset);
    out_.push_back(g.opcode);
    put_u64(out_, g.start);
    put_u64(out_, g.length);
    end_record(out_, at);
  }

  // The length is written directly, not patched, because the CRC below covers it.
  out_.push_back(kFooter);
  put_u64(out_, kFooterContent);
  put_u64(out_, summary_start);
  put_u64(out_, summary_offset_start);
  // From summary_start through the footer's summary_offset_start field.
  put_u32(out_, crc32(out_.data(), out_.size()));
  out_.insert(out_.end(), std::begin(kMagic), std::end(kMagic));
  write_out();
}

// --- reading --------------------------------------------------------------------------------

Summary read_messages(const std::string& path, const MessageCallback& on_message,
                      const ReadOptions& options) {
  try {
    return FileReader(path, on_message, options).run();
  } catch (const Malformed& e) {
    throw std::runtime_error("mcap: " + path + ": " + e.what());
  }
}

Summary read_summary(const std::string& path) { return read_messages(path, nullptr); }

RangeRead read_range(const std::string& path, std::uint64_t start_ns, std::uint64_t end_ns,
                     const MessageCallback& on_message) {
  try {
    IndexedReader indexed(path);
    if (indexed.open()) return indexed.run(start_ns, end_ns, on_message);
  } catch (const Malformed& e) {
    throw std::runtime_error("mcap: " + path + ": " + e.what());
  }
  // Nothing to seek by: scan, keeping the messages of the range.
  RangeRead out;
  const Summary s = read_messages(path, [&](const Message& m) {
    if (m.log_time_ns < start_ns || m.log_time_ns > end_ns) return;
    ++out.messages;
    ++out.message_count[m.channel_id];
    if (on_message) on_message(m);
  });
  out.channels = s.channels;
  for (const auto& [id, ch] : s.channels) out.message_count.emplace(id, 0);
  out.chunks = s.chunks;
  out.chunks_read = s.chunks;
  return out;
}

}  // namespace uav::mcap
