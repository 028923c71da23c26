#include "uav/mcap.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

namespace uav::mcap {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr char kLibrary[] = "uav-follow uav_mcap 1";
constexpr std::size_t kRecordHeader = 1 + 8;  // opcode + content length
constexpr std::size_t kFooterContent = 8 + 8 + 4;
// Large enough to keep write calls rare, small enough that a crash loses little.
constexpr std::size_t kBufferLimit = 64 * 1024;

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

void put_uint(std::vector<std::uint8_t>& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u16(std::vector<std::uint8_t>& b, std::uint16_t v) { put_uint(b, v, 2); }
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) { put_uint(b, v, 4); }
void put_u64(std::vector<std::uint8_t>& b, std::uint64_t v) { put_uint(b, v, 8); }

std::uint32_t checked_u32(std::size_t n, const char* what) {
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error(std::string("mcap: ") + what + " longer than 4 GiB");
  }
  return static_cast<std::uint32_t>(n);
}

void put_str(std::vector<std::uint8_t>& b, const std::string& s) {
  put_u32(b, checked_u32(s.size(), "string"));
  b.insert(b.end(), s.begin(), s.end());
}

void put_string_map(std::vector<std::uint8_t>& b, const std::map<std::string, std::string>& m) {
  std::size_t n = 0;
  for (const auto& [k, v] : m) n += 4 + k.size() + 4 + v.size();
  put_u32(b, checked_u32(n, "map"));
  for (const auto& [k, v] : m) {
    put_str(b, k);
    put_str(b, v);
  }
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
  // A map's u32 byte length must cover whole entries exactly.
  Cursor sub() {
    const std::uint32_t n = u32();
    return Cursor(take(n), n, where_);
  }
  bool done() const { return pos_ == size_; }
  const std::uint8_t* rest(std::size_t* n) {
    *n = size_ - pos_;
    return take(*n);
  }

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
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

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
  std::vector<std::uint8_t> buf_;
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

// One pass over a file: the data section, then the summary, its offsets and the footer.
class FileReader {
 public:
  FileReader(const std::string& path, const MessageCallback& on_message)
      : src_(path), on_message_(on_message) {}

  Summary run() {
    if (src_.size() < sizeof kMagic || std::memcmp(src_.read(sizeof kMagic), kMagic, 8) != 0) {
      throw Malformed("does not start with the MCAP magic");
    }
    while (true) {
      const std::uint64_t at = src_.pos();
      const std::uint32_t crc_before = src_.file_crc();
      if (src_.left() == 0) {
        // Stops at a record boundary without a Footer: an unfinished file, readable up to here.
        if (!seen_header_) throw Malformed("ends after the magic, without a Header");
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
      if (op == kFooter) {
        footer(len, where);
        return s_;
      }
      Cursor c(src_.read(len), len, where);
      if (section_ != Section::kData && summary_record(op, at, len, c, where)) continue;
      record(op, c, at, where, crc_before);
    }
  }

 private:
  enum class Section { kData, kSummary, kSummaryOffsets };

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

  void record(std::uint8_t op, Cursor& c, std::uint64_t at, const std::string& where,
              std::uint32_t crc_before) {
    const bool in_data = section_ == Section::kData;
    switch (op) {
      case kHeader:
        s_.profile = c.str();
        s_.library = c.str();
        seen_header_ = true;
        break;
      case kSchema: {
        const SchemaInfo schema = get_schema(c);
        if (schema.id == 0) break;  // invalid by the spec, to be ignored
        const auto [it, added] = s_.schemas.emplace(schema.id, schema);
        if (!added && !same(it->second, schema)) {
          throw Malformed("Schema " + std::to_string(schema.id) +
                          " redefined differently: " + where);
        }
        break;
      }
      case kChannel: {
        const ChannelInfo ch = get_channel(c);
        if (ch.schema_id != 0 && s_.schemas.count(ch.schema_id) == 0) {
          throw Malformed(where + " (channel " + std::to_string(ch.id) +
                          ") refers to unknown schema " + std::to_string(ch.schema_id));
        }
        const auto [it, added] = s_.channels.emplace(ch.id, ch);
        if (!added && !same(it->second, ch)) {
          throw Malformed("Channel " + std::to_string(ch.id) + " redefined differently: " + where);
        }
        s_.message_count.emplace(ch.id, 0);
        break;
      }
      case kMessage:
        if (!in_data) throw Malformed(where + " in the summary section");
        message(c, at, where);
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
      case kStatistics: {
        if (in_data) throw Malformed(where + " in the data section");
        if (stats_) throw Malformed("second Statistics record: " + where);
        Statistics st;
        st.message_count = c.u64();
        st.schema_count = c.u16();
        st.channel_count = c.u32();
        c.u32();  // attachment_count
        c.u32();  // metadata_count
        c.u32();  // chunk_count
        st.message_start_time = c.u64();
        st.message_end_time = c.u64();
        st.channel_message_counts = get_count_map(c);
        stats_ = st;
        break;
      }
      case kChunk:
        // Would need decompression to count its messages; this project never writes chunks.
        throw Malformed(where + ": chunked files are not supported by this reader");
      case kMessageIndex:
      case kAttachment:
      case kMetadata:
        if (!in_data) throw Malformed(where + " in the summary section");
        break;  // nothing here depends on them
      case kChunkIndex:
      case kAttachmentIndex:
      case kMetadataIndex:
      case kSummaryOffset:
        if (in_data) throw Malformed(where + " in the data section");
        break;
      default:
        break;  // unknown or extension opcodes: skipped, as the spec asks of readers
    }
  }

  void message(Cursor& c, std::uint64_t at, const std::string& where) {
    Message m;
    m.channel_id = c.u16();
    m.sequence = c.u32();
    m.log_time_ns = c.u64();
    m.publish_time_ns = c.u64();
    m.data = c.rest(&m.size);
    const auto ch = s_.channels.find(m.channel_id);
    if (ch == s_.channels.end()) {
      throw Malformed(where + " is on unknown channel " + std::to_string(m.channel_id));
    }
    const auto [last, first_on_channel] = last_time_.emplace(m.channel_id, m.log_time_ns);
    if (!first_on_channel) {
      if (m.log_time_ns < last->second && s_.log_times_monotonic) {
        s_.log_times_monotonic = false;
        s_.non_monotonic = "channel " + std::to_string(m.channel_id) + " (" + ch->second.topic +
                           "): " + at_offset("log time " + std::to_string(m.log_time_ns), at) +
                           " is earlier than the previous " + std::to_string(last->second);
      }
      last->second = m.log_time_ns;
    }
    if (s_.messages == 0 || m.log_time_ns < s_.first_log_time) s_.first_log_time = m.log_time_ns;
    if (s_.messages == 0 || m.log_time_ns > s_.last_log_time) s_.last_log_time = m.log_time_ns;
    ++s_.messages;
    ++s_.message_count[m.channel_id];
    if (on_message_) on_message_(m);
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
    src_.read(len - kFooterContent);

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
    if (stats_) {
      check_statistics(*stats_, s_);
      s_.statistics_match = true;
    }
    s_.has_footer = true;
  }

  Source src_;
  const MessageCallback& on_message_;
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
};

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = kCrcTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

// --- Writer ---------------------------------------------------------------------------------

Writer::Writer(const std::string& path, const std::string& profile) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("mcap: cannot open " + path + " for writing: " + std::strerror(errno));
  }
  // Our own buffer holds whole records; unbuffered stdio then hands the file whole records only.
  std::setvbuf(file_, nullptr, _IONBF, 0);
  buffer_.reserve(kBufferLimit + 1024);
  buffer_.insert(buffer_.end(), std::begin(kMagic), std::end(kMagic));
  const std::size_t at = begin_record(kHeader);
  put_str(buffer_, profile);
  put_str(buffer_, kLibrary);
  end_record(at);
  flush();
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; callers who care call close() themselves.
  }
}

std::size_t Writer::begin_record(std::uint8_t opcode) {
  buffer_.push_back(opcode);
  const std::size_t length_at = buffer_.size();
  put_u64(buffer_, 0);  // patched by end_record
  return length_at;
}

void Writer::end_record(std::size_t length_at) {
  const std::uint64_t length = buffer_.size() - length_at - 8;
  for (int i = 0; i < 8; ++i) buffer_[length_at + i] = static_cast<std::uint8_t>(length >> (8 * i));
}

void Writer::put_schema(const SchemaInfo& s) {
  const std::size_t at = begin_record(kSchema);
  put_u16(buffer_, s.id);
  put_str(buffer_, s.name);
  put_str(buffer_, s.encoding);
  put_str(buffer_, s.data);
  end_record(at);
}

void Writer::put_channel(const ChannelInfo& c) {
  const std::size_t at = begin_record(kChannel);
  put_u16(buffer_, c.id);
  put_u16(buffer_, c.schema_id);
  put_str(buffer_, c.topic);
  put_str(buffer_, c.message_encoding);
  put_string_map(buffer_, c.metadata);
  end_record(at);
}

void Writer::write_buffer() {
  if (buffer_.empty()) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    // "PATH: CAUSE", as every file the recorder writes: "run.mcap: No space left on device".
    throw std::runtime_error(path_ + ": " + std::strerror(errno));
  }
  data_crc_ = crc32(buffer_.data(), buffer_.size(), data_crc_);
  written_ += buffer_.size();
  buffer_.clear();
}

void Writer::require_open() const {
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
  SchemaInfo s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  // Written at once: the spec wants a Schema before any Channel that uses it.
  put_schema(s);
  schemas_.push_back(std::move(s));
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
  ChannelInfo c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic,
                message_encoding, metadata};
  put_channel(c);
  channels_.push_back(std::move(c));
  channel_counts_.push_back(0);
  return channels_.back().id;
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size) {
  require_open();
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("mcap: unknown channel id " + std::to_string(channel_id));
  }
  const std::size_t at = begin_record(kMessage);
  put_u16(buffer_, channel_id);
  put_u32(buffer_, sequence);
  put_u64(buffer_, log_time_ns);
  put_u64(buffer_, publish_time_ns);
  if (size > 0) buffer_.insert(buffer_.end(), data, data + size);
  end_record(at);

  if (messages_ == 0 || log_time_ns < start_time_) start_time_ = log_time_ns;
  if (messages_ == 0 || log_time_ns > end_time_) end_time_ = log_time_ns;
  ++messages_;
  ++channel_counts_[channel_id - 1];
  if (buffer_.size() >= kBufferLimit) write_buffer();
}

void Writer::flush() {
  require_open();
  write_buffer();
  if (std::fflush(file_) != 0) {
    throw std::runtime_error(path_ + ": " + std::strerror(errno));
  }
}

void Writer::close() {
  if (file_ == nullptr) return;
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
  write_buffer();
  const std::size_t data_end = begin_record(kDataEnd);
  put_u32(buffer_, data_crc_);  // everything from the leading magic up to this record
  end_record(data_end);
  write_buffer();

  // The summary goes to the buffer as a whole so its CRC and group offsets come from one place.
  const std::uint64_t summary_start = written_;
  auto here = [&] { return written_ + buffer_.size(); };
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, std::uint64_t start) {
    if (here() > start) groups.push_back({opcode, start, here() - start});
  };
  std::uint64_t start = here();
  for (const SchemaInfo& s : schemas_) put_schema(s);
  group(kSchema, start);
  start = here();
  for (const ChannelInfo& c : channels_) put_channel(c);
  group(kChannel, start);
  start = here();
  const std::size_t stats = begin_record(kStatistics);
  put_u64(buffer_, messages_);
  put_u16(buffer_, static_cast<std::uint16_t>(schemas_.size()));
  put_u32(buffer_, static_cast<std::uint32_t>(channels_.size()));
  put_u32(buffer_, 0);  // attachment_count
  put_u32(buffer_, 0);  // metadata_count
  put_u32(buffer_, 0);  // chunk_count
  put_u64(buffer_, start_time_);
  put_u64(buffer_, end_time_);
  put_u32(buffer_, static_cast<std::uint32_t>(channels_.size() * (2 + 8)));
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    put_u16(buffer_, channels_[i].id);
    put_u64(buffer_, channel_counts_[i]);
  }
  end_record(stats);
  group(kStatistics, start);

  const std::uint64_t summary_offset_start = here();
  for (const Group& g : groups) {
    const std::size_t at = begin_record(kSummaryOffset);
    buffer_.push_back(g.opcode);
    put_u64(buffer_, g.start);
    put_u64(buffer_, g.length);
    end_record(at);
  }

  // The length is written directly, not patched, because the CRC below covers it.
  buffer_.push_back(kFooter);
  put_u64(buffer_, kFooterContent);
  put_u64(buffer_, summary_start);
  put_u64(buffer_, summary_offset_start);
  // From summary_start through the footer's summary_offset_start field.
  put_u32(buffer_, crc32(buffer_.data(), buffer_.size()));
  buffer_.insert(buffer_.end(), std::begin(kMagic), std::end(kMagic));
  write_buffer();
}

// --- reading --------------------------------------------------------------------------------

Summary read_messages(const std::string& path, const MessageCallback& on_message) {
  try {
    return FileReader(path, on_message).run();
  } catch (const Malformed& e) {
    throw std::runtime_error("mcap: " + path + ": " + e.what());
  }
}

Summary read_summary(const std::string& path) { return read_messages(path, nullptr); }

}  // namespace uav::mcap
