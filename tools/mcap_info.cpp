// uav_mcap_info: what an MCAP file holds, and whether it is one we would accept as a recording.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "uav/fatal.hpp"
#include "uav/mcap.hpp"

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: uav_mcap_info FILE [--range START_S END_S]\n"
               "Prints the schemas, the channels with their message counts, the first and last\n"
               "log time and the chunks of an MCAP file, after checking it record by record\n"
               "(every chunk decompressed, its CRC and its message indexes checked, the chunk\n"
               "index and statistics of the summary compared with what the file holds).\n"
               "--range: also reads the messages with START_S <= log time <= END_S (seconds)\n"
               "through the chunk index, as a seeking reader does, and prints their counts per\n"
               "channel (a file without a chunk index is scanned instead).\n"
               "Exit status: 0 if the file is complete and log times never decrease within a\n"
               "channel; 1 if it is malformed, unfinished (no footer: an interrupted run) or\n"
               "has a channel whose log times go backwards; 2 on a usage error.\n");
}

std::string seconds(std::uint64_t ns) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%llu.%09llu s", static_cast<unsigned long long>(ns / 1000000000u),
                static_cast<unsigned long long>(ns % 1000000000u));
  return buf;
}

// Seconds as a non-negative number, to nanoseconds; false if it is not one.
bool parse_seconds(const char* text, std::uint64_t* ns) {
  char* end = nullptr;
  const double s = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(s) || s < 0.0 || s > 1.8e10) return false;
  *ns = static_cast<std::uint64_t>(std::llround(s * 1e9));
  return true;
}

int run(int argc, char** argv) {
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  std::uint64_t range_start = 0, range_end = 0;
  const bool range = argc == 5 && std::strcmp(argv[2], "--range") == 0;
  if ((argc != 2 && !range) || argv[1][0] == '-') {
    usage(stderr);
    return 2;
  }
  if (range && (!parse_seconds(argv[3], &range_start) || !parse_seconds(argv[4], &range_end) ||
                range_end < range_start)) {
    std::fprintf(stderr, "error: --range wants START_S END_S, seconds, START_S <= END_S: %s %s\n",
                 argv[3], argv[4]);
    return 2;
  }
  const std::string path = argv[1];
  uav::mcap::Summary s;
  try {
    s = uav::mcap::read_summary(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  std::printf("file: %s\n", path.c_str());
  std::printf("profile: \"%s\"  library: \"%s\"\n", s.profile.c_str(), s.library.c_str());
  std::printf("messages: %llu\n", static_cast<unsigned long long>(s.messages));
  if (s.messages > 0) {
    std::printf("log time: first %s, last %s, span %s\n", seconds(s.first_log_time).c_str(),
                seconds(s.last_log_time).c_str(),
                seconds(s.last_log_time - s.first_log_time).c_str());
  }
  std::printf("schemas: %zu\n", s.schemas.size());
  for (const auto& [id, schema] : s.schemas) {
    std::printf("  %u: %s (%s, %zu bytes)\n", static_cast<unsigned>(id), schema.name.c_str(),
                schema.encoding.c_str(), schema.data.size());
  }
  std::printf("channels: %zu\n", s.channels.size());
  for (const auto& [id, ch] : s.channels) {
    const auto schema = s.schemas.find(ch.schema_id);
    std::printf("  %u: %s [%s, schema %s] %llu messages\n", static_cast<unsigned>(id),
                ch.topic.c_str(), ch.message_encoding.c_str(),
                schema == s.schemas.end() ? "none" : schema->second.name.c_str(),
                static_cast<unsigned long long>(s.message_count[id]));
  }
  if (s.chunks == 0) {
    std::printf("chunks: none (every message in the data section: no index)\n");
  } else {
    std::string kinds;
    for (const auto& [compression, n] : s.chunk_compression) {
      kinds += (kinds.empty() ? "" : ", ") +
               (compression.empty() ? std::string("none") : compression) + " " + std::to_string(n);
    }
    std::printf(
        "chunks: %llu (%s), %llu bytes stored for %llu uncompressed (%.1f%%), %llu "
        "messages in chunks\n",
        static_cast<unsigned long long>(s.chunks), kinds.c_str(),
        static_cast<unsigned long long>(s.chunk_compressed_bytes),
        static_cast<unsigned long long>(s.chunk_uncompressed_bytes),
        s.chunk_uncompressed_bytes > 0 ? 100.0 * static_cast<double>(s.chunk_compressed_bytes) /
                                             static_cast<double>(s.chunk_uncompressed_bytes)
                                       : 0.0,
        static_cast<unsigned long long>(s.messages_in_chunks));
  }
  std::printf("metadata: %zu\n", s.metadata.size());
  for (const auto& m : s.metadata) {
    std::printf("  %s:", m.name.c_str());
    for (const auto& [k, v] : m.entries) std::printf(" %s=%s", k.c_str(), v.c_str());
    std::printf("\n");
  }
  std::printf("attachments: %zu\n", s.attachments.size());
  for (const auto& a : s.attachments) {
    std::printf("  %s (%s, %zu bytes)\n", a.name.c_str(), a.media_type.c_str(), a.data.size());
  }
  std::printf("checks: footer %s, statistics %s, data CRC %s, summary CRC %s",
              s.has_footer ? "present" : "MISSING", s.statistics_match ? "agree" : "absent",
              s.data_crc_verified ? "ok" : "not stored",
              s.summary_crc_verified ? "ok" : "not stored");
  if (s.chunks > 0) {
    std::printf(", chunk CRCs %s, message indexes %s, chunk index %s",
                s.chunk_crcs_verified ? "ok" : "not all stored",
                s.message_indexes_match ? "agree" : "absent",
                s.chunk_index_match ? "agrees"
                : s.has_footer      ? "absent"
                                    : "not written (no summary)");
  }
  std::printf("\n");

  if (range) {
    uav::mcap::RangeRead r;
    try {
      r = uav::mcap::read_range(path, range_start, range_end, nullptr);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 1;
    }
    std::printf("range %s - %s: %llu messages, ", seconds(range_start).c_str(),
                seconds(range_end).c_str(), static_cast<unsigned long long>(r.messages));
    if (r.indexed) {
      std::printf("through the chunk index (%llu of %llu chunks read)\n",
                  static_cast<unsigned long long>(r.chunks_read),
                  static_cast<unsigned long long>(r.chunks));
    } else {
      std::printf("by a scan (no chunk index)\n");
    }
    for (const auto& [id, ch] : r.channels) {
      std::printf("  %u: %s %llu messages\n", static_cast<unsigned>(id), ch.topic.c_str(),
                  static_cast<unsigned long long>(r.message_count[id]));
    }
  }

  int status = 0;
  if (!s.has_footer) {
    std::fprintf(stderr, "error: %s is unfinished: the data section stops without a footer%s\n",
                 path.c_str(), s.has_data_end ? " (summary cut short)" : "");
    status = 1;
  }
  if (!s.log_times_monotonic) {
    std::fprintf(stderr, "error: log times go backwards: %s\n", s.non_monotonic.c_str());
    status = 1;
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  return uav::fatal::guarded_main("uav_mcap_info", [&] { return run(argc, argv); });
}
