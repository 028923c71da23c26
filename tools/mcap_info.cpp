// uav_mcap_info: what an MCAP file holds, and whether it is one we would accept as a recording.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "uav/fatal.hpp"
#include "uav/mcap.hpp"

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: uav_mcap_info FILE\n"
               "Prints the schemas, the channels with their message counts and the first and\n"
               "last log time of an MCAP file, after checking it record by record.\n"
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

int run(int argc, char** argv) {
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  if (argc != 2 || argv[1][0] == '-') {
    usage(stderr);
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
  std::printf("checks: footer %s, statistics %s, data CRC %s, summary CRC %s\n",
              s.has_footer ? "present" : "MISSING", s.statistics_match ? "agree" : "absent",
              s.data_crc_verified ? "ok" : "not stored",
              s.summary_crc_verified ? "ok" : "not stored");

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
