// A stand-alone subscriber of geometry_msgs/msg/TwistStamped over DDS, as a ROS 2 node on
// Cyclone DDS would subscribe: the type from the tests' own IDL copy, the topic name given.
// It runs as a separate process in tests/sinks/test_dds_sink.cpp.
//
// Usage: dds_twist_listener DOMAIN DDS_TOPIC COUNT TIMEOUT_S MODE
//   MODE normal: a reliable keep-all typed reader and a second reader of the raw serialised
//                samples; prints "ready" once both matched a writer, "synced" once both
//                received a sample, then, from the first sample with a non-zero twist on,
//                one line per sample, and exits after COUNT of each or TIMEOUT_S seconds:
//                  sample SEC NANOSEC FRAME_ID VX VY VZ WX WY WZ LATENCY_NS
//                  raw ENCAPSULATION SIZE SEC NANOSEC FRAME_ID VX VY VZ WX WY WZ
//                (raw: the CDR bytes decoded by hand, ENCAPSULATION the first two bytes in
//                hex; LATENCY_NS the wall-clock time of the take minus the stamp).
//   MODE slow:   a reliable keep-all reader with room for one sample that never takes; prints
//                "ready" once matched and exits after TIMEOUT_S seconds.
// Prints "done N" (N typed samples) at the end; exit code 0, or 2 on bad usage or DDS errors.

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "ros2_twist_stamped_copy.h"

namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void die(const char* what, dds_return_t rc) {
  std::fprintf(stderr, "dds_twist_listener: %s: %s\n", what, dds_strretcode(rc));
  std::exit(2);
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Reads a little-endian value of type T at `at` of the CDR body (after the 4-byte header).
template <typename T>
bool get(const std::vector<unsigned char>& bytes, std::size_t& at, T& out) {
  // XCDR1: every primitive is aligned to its size (at most 8) from the start of the body.
  at = (at + sizeof(T) - 1) / sizeof(T) * sizeof(T);
  if (4 + at + sizeof(T) > bytes.size()) return false;
  std::memcpy(&out, bytes.data() + 4 + at, sizeof(T));
  at += sizeof(T);
  return true;
}

bool all_zero(const double* v) {
  for (int i = 0; i < 6; ++i) {
    if (v[i] != 0) return false;
  }
  return true;
}

/// Prints a raw sample unless it is part of the warm-up (see main); true when printed.
bool print_raw(ddsi_serdata* sd, bool& started) {
  std::vector<unsigned char> bytes(ddsi_serdata_size(sd));
  ddsi_serdata_to_ser(sd, 0, bytes.size(), bytes.data());
  std::size_t at = 0;
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  std::uint32_t length = 0;
  bool ok = bytes.size() >= 4 && get(bytes, at, sec) && get(bytes, at, nanosec) &&
            get(bytes, at, length) && length >= 1 && 4 + at + length <= bytes.size();
  std::string frame_id;
  double v[6] = {};
  if (ok) {
    frame_id.assign(reinterpret_cast<const char*>(bytes.data() + 4 + at), length - 1);
    ok = bytes[4 + at + length - 1] == 0;  // CDR strings carry their terminating NUL
    at += length;
    for (double& x : v) ok = ok && get(bytes, at, x);
  }
  if (!ok) {
    std::printf("raw malformed %zu\n", bytes.size());
    return true;
  }
  if (!started && all_zero(v)) return false;
  started = true;
  std::printf("raw %02x%02x %zu %" PRId32 " %" PRIu32 " %s %.17g %.17g %.17g %.17g %.17g %.17g\n",
              bytes[0], bytes[1], bytes.size(), sec, nanosec, frame_id.c_str(), v[0], v[1], v[2],
              v[3], v[4], v[5]);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: dds_twist_listener DOMAIN DDS_TOPIC COUNT TIMEOUT_S MODE\n");
    return 2;
  }
  const auto domain = static_cast<dds_domainid_t>(std::strtoul(argv[1], nullptr, 10));
  const char* topic_name = argv[2];
  const long count = std::strtol(argv[3], nullptr, 10);
  const double timeout_s = std::strtod(argv[4], nullptr);
  const std::string mode = argv[5];
  if (mode != "normal" && mode != "slow") {
    std::fprintf(stderr, "dds_twist_listener: MODE must be normal or slow\n");
    return 2;
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);

  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  if (participant < 0) die("participant", participant);
  const dds_entity_t topic = dds_create_topic(
      participant, &geometry_msgs_msg_dds__TwistStamped__desc, topic_name, nullptr, nullptr);
  if (topic < 0) die("topic", topic);

  // Reliable as a ROS 2 subscription; keep-all so that the test sees every sample.
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos, 1, &xcdr1);  // what rmw_cyclonedds' readers accept
  if (mode == "slow") dds_qset_resource_limits(qos, 1, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  const dds_entity_t typed = dds_create_reader(participant, topic, qos, nullptr);
  if (typed < 0) die("reader", typed);
  dds_entity_t raw = 0;
  if (mode == "normal") {
    raw = dds_create_reader(participant, topic, qos, nullptr);
    if (raw < 0) die("raw reader", raw);
  }
  dds_delete_qos(qos);

  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  auto matched = [](dds_entity_t reader) {
    dds_subscription_matched_status_t st{};
    return dds_get_subscription_matched_status(reader, &st) == 0 && st.current_count > 0;
  };
  while (!(matched(typed) && (raw == 0 || matched(raw))) && Clock::now() < deadline) {
    dds_sleepfor(DDS_MSECS(5));
  }
  std::printf("ready\n");

  // A reader that has just matched a writer may miss the first samples (DDS volatile: the
  // reader joins the writer's stream at the first heartbeat it sees). The test therefore
  // sends zero twists until this prints "synced" (both readers received something), and
  // leading zero twists are not printed or counted.
  long received = 0;
  long raw_received = 0;
  bool typed_started = false;
  bool raw_started = false;
  bool typed_seen = false;
  bool raw_seen = false;
  bool synced = false;
  if (mode == "normal") {
    const dds_entity_t waitset = dds_create_waitset(participant);
    const dds_entity_t typed_cond = dds_create_readcondition(typed, DDS_ANY_STATE);
    const dds_entity_t raw_cond = dds_create_readcondition(raw, DDS_ANY_STATE);
    dds_waitset_attach(waitset, typed_cond, 0);
    dds_waitset_attach(waitset, raw_cond, 1);
    while ((received < count || raw_received < count) && Clock::now() < deadline) {
      dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(50));
      // Typed first, so that the latency is not that of the raw reader's printing.
      void* samples[1] = {nullptr};
      dds_sample_info_t info[1];
      while (dds_take(typed, samples, info, 1, 1) > 0) {
        const std::int64_t now = wall_ns();
        if (info[0].valid_data) {
          typed_seen = true;
          const auto* m = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(samples[0]);
          const double v[6] = {m->twist.linear.x,  m->twist.linear.y,  m->twist.linear.z,
                               m->twist.angular.x, m->twist.angular.y, m->twist.angular.z};
          if (typed_started || !all_zero(v)) {
            typed_started = true;
            const std::int64_t stamp =
                std::int64_t{m->header.stamp.sec} * 1'000'000'000 + m->header.stamp.nanosec;
            std::printf("sample %" PRId32 " %" PRIu32
                        " %s %.17g %.17g %.17g %.17g %.17g %.17g %" PRId64 "\n",
                        m->header.stamp.sec, m->header.stamp.nanosec, m->header.frame_id, v[0],
                        v[1], v[2], v[3], v[4], v[5], now - stamp);
            ++received;
          }
        }
        dds_return_loan(typed, samples, 1);
        samples[0] = nullptr;
      }
      if (!synced && typed_seen && raw_seen) {
        synced = true;
        std::printf("synced\n");
      }
      ddsi_serdata* sd = nullptr;
      while (dds_takecdr(raw, &sd, 1, info, DDS_ANY_STATE) > 0) {
        if (info[0].valid_data) {
          raw_seen = true;
          if (print_raw(sd, raw_started)) ++raw_received;
        }
        ddsi_serdata_unref(sd);
        sd = nullptr;
      }
    }
  } else {
    while (Clock::now() < deadline) dds_sleepfor(DDS_MSECS(20));
  }
  std::printf("done %ld\n", received);
  dds_delete(participant);
  return 0;
}
